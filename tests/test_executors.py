"""The executors: every job comes back once, as it finishes, on local workers and on a local
Ray cluster; a job that raises or kills its worker runs again, then is told with its reason;
a benchmark cut off part way resumes from the trials it wrote."""

from __future__ import annotations

import json
import sys

import pytest

import executor_jobs
from spotgrasp.bench import dynamic
from spotgrasp.bench.dynamic import bench_dynamic
from spotgrasp.executors import (
    WORKER_DIED,
    ExecutorConfig,
    ExecutorError,
    ResultLog,
    ResumeMismatch,
    run_jobs,
)

EXECUTORS = [ExecutorConfig("local", workers=2), ExecutorConfig("ray", workers=2)]
STRATEGIES = ("two-stage", "continuous")


@pytest.fixture(params=EXECUTORS, ids=lambda config: config.kind)
def executor(request) -> ExecutorConfig:
    if request.param.kind == "ray":
        request.getfixturevalue("ray_cluster")
    return request.param


def outcomes(results) -> dict[str, tuple]:
    return {r.job[0]: (r.value, r.error, r.attempts) for r in results}


def earlier_errors(results) -> dict[str, tuple[str, ...]]:
    return {r.job[0]: r.earlier_errors for r in results}


def test_every_job_comes_back_once(executor, tmp_path):
    jobs = [(f"job{i}", "ok") for i in range(5)]
    results = list(run_jobs(executor_jobs.scripted, jobs, shared=str(tmp_path), config=executor))
    assert outcomes(results) == {f"job{i}": (f"job{i}", None, 1) for i in range(5)}


def test_a_job_that_raises_runs_again_then_is_told_with_its_reason(executor, tmp_path):
    jobs = [("flaky", "raise_once"), ("broken", "raise"), ("fine", "ok")]
    results = list(run_jobs(executor_jobs.scripted, jobs, shared=str(tmp_path), config=executor))
    assert outcomes(results) == {
        "flaky": ("flaky", None, 2),
        "broken": (None, "error: ValueError: broken is broken", 2),
        "fine": ("fine", None, 1),
    }
    assert earlier_errors(results) == {  # a retried job keeps why it was retried
        "flaky": ("error: ValueError: flaky is broken",),
        "broken": ("error: ValueError: broken is broken",),
        "fine": (),
    }


def test_a_killed_worker_loses_no_job(executor, tmp_path):
    jobs = [("dies_once", "die_once"), ("dies", "die"), *[(f"job{i}", "ok") for i in range(4)]]
    results = run_jobs(executor_jobs.scripted, jobs, shared=str(tmp_path), config=executor)
    assert outcomes(results) == {
        "dies_once": ("dies_once", None, 2),
        "dies": (None, WORKER_DIED, 2),
        **{f"job{i}": (f"job{i}", None, 1) for i in range(4)},
    }


def test_each_worker_runs_one_thread(executor):
    results = run_jobs(executor_jobs.torch_threads, [0, 1], config=executor)
    assert [r.value for r in results] == [1, 1]


def test_ray_missing_is_one_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    with pytest.raises(ExecutorError, match=r"Ray is not installed \(pip install"):
        list(run_jobs(executor_jobs.scripted, [("a", "ok")], config=ExecutorConfig("ray")))


def fake_bench(monkeypatch, trial, **options) -> dict:
    monkeypatch.setattr(dynamic, "_run_one", trial)
    return bench_dynamic(scenes=3, strategies=STRATEGIES, **options)


def per_scene(report: dict) -> list[tuple]:
    keys = ("scene", "strategy", "success", "failure", "grasp_time_s", "retried")
    return [tuple(t[k] for k in keys) for t in report["trials"]]


def test_a_bench_on_ray_has_the_same_trials_as_on_local_workers(monkeypatch, ray_cluster):
    local = fake_bench(monkeypatch, executor_jobs.fake_trial, executor=EXECUTORS[0])
    on_ray = fake_bench(monkeypatch, executor_jobs.fake_trial, executor=EXECUTORS[1])
    assert per_scene(on_ray) == per_scene(local)
    assert len(local["trials"]) == 6 and local["retried"] == on_ray["retried"] == 1
    broken = [t for t in on_ray["trials"] if t["failure"] and t["failure"].startswith("error")]
    assert [(t["scene"], t["strategy"]) for t in broken] == [(1, "two-stage")]
    assert broken[0]["failure"] == "error: ValueError: two-stage cannot grasp scene 1"
    assert on_ray["summary"]["two-stage"]["trials"] == 3


class CutOff(Exception):
    """The run is stopped part way, as a Ctrl-C or a lost machine would."""


def test_resume_keeps_the_trials_written_and_runs_only_the_rest(monkeypatch, tmp_path):
    trials_file = tmp_path / "dynamic_grasp.trials.jsonl"

    def stop_after_two(done: int, total: int) -> None:
        if done == 2:
            raise CutOff

    with pytest.raises(CutOff):
        fake_bench(
            monkeypatch,
            executor_jobs.fake_trial,
            executor=ExecutorConfig("local", workers=1),
            trials_file=trials_file,
            progress=stop_after_two,
        )
    with trials_file.open("a") as torn:
        torn.write('{"scene": 2, "strat')  # the machine went down mid-line
    resumed = fake_bench(
        monkeypatch, executor_jobs.slow_grasp_trial, trials_file=trials_file, executor=EXECUTORS[0]
    )
    first = [t for t in resumed["trials"] if t["grasp_time_s"] != 99.0]
    assert len(first) == 2 and resumed["resumed"] == 2 and len(resumed["trials"]) == 6
    assert len(trials_file.read_text().splitlines()) == 1 + 6  # the header and every trial
    with pytest.raises(ResumeMismatch, match="choose a new --out"):
        with ResultLog(trials_file, {"seed": 1, "detectors_sha256": resumed["detectors_sha256"]}):
            pass
    assert json.loads(trials_file.read_text().splitlines()[0])["header"]["seed"] == 0


@pytest.mark.slow
def test_a_real_trial_ends_the_same_on_ray_as_on_a_local_worker(ray_cluster):
    """Scene 0 with the continuous strategy, whose servo reaches without OMPL there (planning
    is not seeded yet): 20-60 s of CPU for each of the two runs."""
    options = {"scenes": 1, "strategies": ("continuous",)}
    local = bench_dynamic(**options, executor=ExecutorConfig(workers=1))
    on_ray = bench_dynamic(**options, executor=EXECUTORS[1])
    assert per_scene(on_ray) == per_scene(local)
    assert local["trials"][0]["phases"] == on_ray["trials"][0]["phases"]
