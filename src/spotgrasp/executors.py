"""Independent jobs on worker processes, here (`local`) or on a Ray cluster (`ray`), each result
handed back as it finishes; and the log of finished results that lets a cut-off run resume.

A job is `fn(shared, job)`: `fn` a module-level function, `shared` what every job reads (sent
once per Ray cluster, once per job locally), `job` the job's own arguments, all picklable. A job
that raises, or whose worker process dies, runs once more, then comes back as a failure with its
reason ("error: ValueError: ...", "worker_died"): no job is lost. Workers are pinned to one CPU
each (one thread for OpenMP, BLAS, OpenCV and the software renderer), so N workers load N cores
and no more.
"""

from __future__ import annotations

import importlib.util
import json
import logging
import multiprocessing
import os
import socket
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from spotgrasp.files import write_text

log = logging.getLogger(__name__)

EXECUTORS = ("local", "ray")
RETRIES = 1  # a job that raises or loses its worker runs once more (issue 25)
WORKER_DIED = "worker_died"
# each worker is one CPU: thread pools sized by these read them when their library loads
# (LP_NUM_THREADS: Mesa's llvmpipe, the EGL renderer's software rasteriser, when a World opens)
ONE_THREAD = {
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "OPENCV_FOR_THREADS_NUM": "1",
    "LP_NUM_THREADS": "1",
}
CONNECT_TIMEOUT_S = 5.0  # to a cluster's head, before Ray's own retries (minutes) begin
RAY_MISSING = "--executor ray: Ray is not installed (pip install 'spotgrasp[ray]')"


class ExecutorError(RuntimeError):
    """The executor cannot run here (Ray missing, a cluster that does not answer)."""


@dataclass(frozen=True)
class ExecutorConfig:
    """Where jobs run: `local` worker processes, or Ray tasks of one CPU each."""

    kind: str = "local"  # local | ray
    workers: int = 2  # local: processes; ray without a cluster to join: the CPUs it starts
    address: str | None = None  # ray: the cluster to join (else RAY_ADDRESS, else a new one)

    def cluster(self) -> str | None:
        """The Ray cluster to join: --address, else RAY_ADDRESS; None: start one (or local)."""
        return (self.address or os.environ.get("RAY_ADDRESS")) if self.kind == "ray" else None

    def describe(self) -> str:
        """The command-line options that select this executor."""
        if self.kind == "local":
            return f"--workers {self.workers}"
        cluster = self.cluster()
        return "--executor ray " + (
            f"--address {cluster}" if cluster else f"--workers {self.workers}"
        )


DEFAULT_EXECUTOR = ExecutorConfig()


@dataclass(frozen=True)
class JobResult:
    """One job's end: its value, or the reason its last attempt failed; and why the attempts
    before it failed."""

    job: Any
    value: Any
    error: str | None
    attempts: int
    earlier_errors: tuple[str, ...] = ()


def run_jobs(
    fn: Callable[[Any, Any], Any],
    jobs: Iterable[Any],
    *,
    shared: Any = None,
    config: ExecutorConfig = DEFAULT_EXECUTOR,
) -> Iterator[JobResult]:
    """Run `fn(shared, job)` for every job; yield each result as it finishes (in any order)."""
    jobs = list(jobs)
    check_available(config)
    if not jobs:
        return iter(())
    if config.kind == "ray":
        return _run_on_ray(fn, jobs, shared, config)
    return _run_locally(fn, jobs, shared, config.workers)


def check_available(config: ExecutorConfig) -> None:
    """Raise ExecutorError, before any work starts, when `config` cannot run here."""
    if config.kind not in EXECUTORS:
        raise ExecutorError(
            f"--executor: expected one of {', '.join(EXECUTORS)}, got '{config.kind}'"
        )
    if config.kind == "ray" and importlib.util.find_spec("ray") is None:
        raise ExecutorError(RAY_MISSING)
    address = config.cluster()
    host, _, port = (address or "").rpartition(":")
    if host and port.isdigit() and "://" not in address:  # not "auto" nor a ray:// client
        try:
            socket.create_connection((host, int(port)), timeout=CONNECT_TIMEOUT_S).close()
        except OSError as error:
            raise ExecutorError(
                f"--address: no Ray cluster answers at {address} ({error})"
            ) from None


def attempt(fn: Callable[[Any, Any], Any], shared: Any, job: Any) -> tuple[bool, Any]:
    """One attempt in a worker: (True, value), or (False, the reason it raised)."""
    os.environ.update(ONE_THREAD)  # before the job imports what reads them
    try:
        return True, fn(shared, job)
    except Exception as error:  # a job's bug or a simulator's failure, told as a failed job
        return False, f"error: {type(error).__name__}: {error}"


def _quiet_worker() -> None:
    """Workers' native chatter (pybullet's EGL plugin) would bury the progress bar."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.dup2(devnull, 2)


def _run_locally(fn, jobs: Sequence[Any], shared: Any, workers: int) -> Iterator[JobResult]:
    """One single-process pool per worker, one job in each at a time: a pool that breaks names
    the job that broke it, and only that pool is replaced."""
    context = multiprocessing.get_context("spawn")  # each worker builds its own simulators

    def new_pool() -> ProcessPoolExecutor:
        return ProcessPoolExecutor(max_workers=1, mp_context=context, initializer=_quiet_worker)

    waiting: deque[tuple[Any, tuple[str, ...]]] = deque((job, ()) for job in jobs)
    idle = [new_pool() for _ in range(min(workers, len(jobs)))]
    running: dict[Future, tuple[ProcessPoolExecutor, Any, tuple[str, ...]]] = {}
    try:
        while waiting or running:
            while waiting and idle:
                job, failed = waiting.popleft()
                pool = idle.pop()
                running[pool.submit(attempt, fn, shared, job)] = (pool, job, failed)
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in finished:
                pool, job, failed = running.pop(future)
                try:
                    ok, value = future.result()
                except BrokenProcessPool:
                    ok, value = False, WORKER_DIED
                    pool.shutdown(wait=True)
                    pool = new_pool()
                idle.append(pool)
                result = _settle(job, ok, value, failed, waiting)
                if result is not None:
                    yield result
    finally:
        for pool in idle + [pool for pool, _, _ in running.values()]:
            pool.shutdown(wait=False, cancel_futures=True)


def _settle(job, ok: bool, value, failed: tuple[str, ...], waiting: deque) -> JobResult | None:
    """The job's result, or None when it failed and is queued (first) to run again; `failed`:
    why its earlier attempts failed."""
    tries = len(failed) + 1
    if ok:
        return JobResult(job, value, None, tries, failed)
    if tries <= RETRIES:
        log.warning("job %s failed (%s); running it again", job, value)
        waiting.appendleft((job, (*failed, value)))
        return None
    return JobResult(job, None, value, tries, failed)


def _run_on_ray(
    fn, jobs: Sequence[Any], shared: Any, config: ExecutorConfig
) -> Iterator[JobResult]:
    """Ray tasks of one CPU each, retried by this loop (Ray's own retries off, so that each
    failure is counted and told)."""
    import ray  # only here: the local executor needs no Ray (check_available saw it installed)

    started = not ray.is_initialized()
    if started:
        address = config.cluster()
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=config.workers, log_to_driver=False, include_dashboard=False)
    task = ray.remote(num_cpus=1, max_retries=0)(attempt)
    shared_ref = ray.put(shared)
    running: dict[Any, tuple[Any, tuple[str, ...]]] = {}
    waiting: deque[tuple[Any, tuple[str, ...]]] = deque((job, ()) for job in jobs)
    try:
        while waiting or running:
            while waiting:
                job, failed = waiting.popleft()
                running[task.remote(fn, shared_ref, job)] = (job, failed)
            finished, _ = ray.wait(list(running), num_returns=1)
            for ref in finished:
                job, failed = running.pop(ref)
                try:
                    ok, value = ray.get(ref)
                except ray.exceptions.RayError as error:  # the worker, or its node, died
                    log.warning("job %s: %s", job, type(error).__name__)
                    ok, value = False, WORKER_DIED
                result = _settle(job, ok, value, failed, waiting)
                if result is not None:
                    yield result
    finally:
        for ref in running:
            ray.cancel(ref, force=True)
        if started:
            ray.shutdown()


class ResumeMismatch(ValueError):
    """A results log written by a run with other settings than this one."""


class ResultLog:
    """Finished results appended as JSON lines, flushed one by one, after a header line naming
    the run's settings: a run cut off part way resumes from the results it wrote. The file is
    (re)written from the first new result on, so a run that measured nothing leaves it as it
    was."""

    def __init__(self, path: Path, header: dict):
        self.path = path
        self.header = json.loads(json.dumps(header))  # as it reads back: lists, string keys
        self.earlier: list[dict] = []
        self._file: TextIO | None = None  # open from the first append to __exit__

    def __enter__(self) -> ResultLog:
        """Read what an earlier run of the same settings wrote (a torn last line is dropped)."""
        lines = self.path.read_text().splitlines(keepends=True) if self.path.exists() else []
        whole = [json.loads(line) for line in lines if line.endswith("\n")]
        if whole and whole[0] != {"header": self.header}:
            raise ResumeMismatch(
                f"{self.path} was written by a run with {whole[0].get('header')}, not "
                f"{self.header}; choose a new --out"
            )
        self.earlier = whole[1:]
        return self

    def append(self, result: dict) -> None:
        if self._file is None:
            kept = [{"header": self.header}, *self.earlier]
            write_text(self.path, "".join(json.dumps(line) + "\n" for line in kept))
            self._file = self.path.open("a", encoding="utf-8")
        self._file.write(json.dumps(result) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())

    def __exit__(self, *exc: object) -> None:
        if self._file is not None:
            self._file.close()
