"""What every command shares: the option types, bad-input handling (one line, exit code 2),
clean stdout for --json, scene and recorder loading, and progress reporting."""

from __future__ import annotations

import contextlib
import json
import logging
import os
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Annotated, Any

import typer

SceneOption = Annotated[
    Path, typer.Option("--scene", help="Scene YAML file (see configs/scene.yaml).")
]
RecordOption = Annotated[
    Path | None,
    typer.Option("--record", help="Write a Rerun recording to this .rrd file.", dir_okay=False),
]
SpawnOption = Annotated[bool, typer.Option("--spawn", help="Also stream to a new Rerun viewer.")]
JsonOption = Annotated[bool, typer.Option("--json", help="Print one JSON object on stdout.")]
SeedOption = Annotated[int | None, typer.Option("--seed", min=0, help="Override the scene's seed.")]
OutOption = Annotated[Path, typer.Option("--out", file_okay=False, help="Output folder.")]
GeneratorOption = Annotated[
    str, typer.Option("--generator", help="Grasp generator: pose_aware or spherical.")
]
CameraOption = Annotated[str, typer.Option("--camera", help="wrist, spot_left, spot_right or all.")]
ExecutorOption = Annotated[
    str, typer.Option("--executor", help="local (worker processes) or ray (Ray tasks).")
]
AddressOption = Annotated[
    str | None,
    typer.Option(
        "--address",
        help="With --executor ray: the cluster to join, HEAD:6379 (default: RAY_ADDRESS, else "
        "a new local cluster of --workers CPUs).",
    ),
]
WorkersOption = Annotated[
    int,
    typer.Option(
        "--workers",
        min=1,
        help="Worker processes (with --executor ray and no cluster to join: its CPUs).",
    ),
]
ResumeOption = Annotated[
    bool,
    typer.Option("--resume", help="Continue a run cut off part way, from the trials it wrote."),
]


class UsageError(Exception):
    """Bad input from the user: reported as one line, exit code 2."""


def image_size(text: str) -> tuple[int, int]:
    """A --size value, 'WIDTHxHEIGHT', as two positive ints."""
    parts = text.lower().split("x")
    if len(parts) != 2 or not all(p.isdigit() and int(p) > 0 for p in parts):
        raise UsageError(f"--size: expected WIDTHxHEIGHT such as 480x640, got '{text}'")
    return int(parts[0]), int(parts[1])


def fail(message: str) -> typer.Exit:
    typer.echo(f"error: {message}", err=True)
    return typer.Exit(code=2)


@contextlib.contextmanager
def native_output_to_stderr() -> Iterator[Any]:
    """Send what C extensions print (pybullet's EGL plugin talks on fd 1) to stderr.

    Yields a text stream on the real stdout for the command's own output.
    """
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    real_stdout = os.fdopen(os.dup(saved), "w")
    try:
        yield real_stdout
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
        real_stdout.flush()
        real_stdout.close()


def load_scene_option(path: Path, seed: int | None):
    from spotgrasp.config import load_scene

    scene = load_scene(path)
    return scene if seed is None else scene.model_copy(update={"seed": seed})


def recorder_option(path: Path | None, spawn: bool):
    from spotgrasp.record import Recorder

    if path is None and not spawn:
        return Recorder.disabled()
    if path is not None and path.suffix != ".rrd":
        raise UsageError(f"--record: expected a .rrd file name, got '{path}'")
    return Recorder.to_file(path or Path("spotgrasp.rrd"), spawn=spawn)


def run_command(command, as_json: bool, render) -> None:
    """Run a command body with clean stdout; bad input exits 2 with one line."""
    from spotgrasp.config import ConfigError
    from spotgrasp.executors import ExecutorError, ResumeMismatch

    logging.basicConfig(level=logging.INFO, format="%(message)s", stream=sys.stderr)
    import spotgrasp.sim  # noqa: F401 - pybullet's import banner, caught (sim/native_output.py)

    with native_output_to_stderr() as out:
        try:
            result = command()
        except (ConfigError, UsageError, ExecutorError, ResumeMismatch) as error:
            raise fail(str(error)) from None
        if as_json:
            out.write(json.dumps(result) + "\n")
        else:
            out.write(render(result) + "\n")


def executor_option(kind: str, workers: int, address: str | None):
    """The executor the options name; bad combinations are usage errors."""
    from spotgrasp.executors import ExecutorConfig, check_available

    config = ExecutorConfig(kind=kind, workers=workers, address=address)
    check_available(config)
    if address is not None and kind != "ray":
        raise UsageError("--address names a Ray cluster: add --executor ray")
    return config


def trials_file_option(out: Path, name: str, *, resume: bool, what: str) -> Path:
    """The trials file of a resumable benchmark written to `out` as `name`: a report already
    there is continued with --resume, never overwritten."""
    trials_file = out / f"{name}.trials.jsonl"
    if not resume and (trials_file.exists() or (out / f"{name}.json").exists()):
        raise UsageError(
            f"--out: {out} holds a {what} report; pass --resume to continue it from its trials, "
            "or choose a new --out"
        )
    return trials_file


def saved_benchmark(
    out: Path,
    name: str,
    trials_file: Path,
    *,
    table: Callable[[dict], str],
    plot: Callable[[dict, Path], None],
    run: Callable[[Callable[[dict], dict]], dict],
) -> dict:
    """Run a benchmark (`run`, given the function that saves its checkpoints) and save its
    report in `out`: JSON, Markdown and plot, stamped with the machine and commit its workers
    run (read before anything can change) and when it was saved."""
    from spotgrasp.files import write_report
    from spotgrasp.provenance import machine_info

    measured_on = machine_info()

    def save(report: dict) -> dict:
        report = {**report, **measured_on, "saved": machine_info()["date"]}
        plot(report, out / f"{name}.png")
        files = write_report(report, table(report), out, name)
        written = [*files, out / f"{name}.png", trials_file]
        return {**report, "files": [str(f) for f in written]}

    return save(run(save))


def parse_goal(text: str | None):
    from spotgrasp.geometry import SE2

    if text is None:
        return None
    try:
        x, y, yaw = (float(part) for part in text.split(","))
    except ValueError:
        raise UsageError(
            f"--goal: expected 'x,y,yaw' in metres and radians, got '{text}'"
        ) from None
    return SE2(x, y, yaw)


@contextlib.contextmanager
def progress_bar(description: str) -> Iterator[Callable[..., None]]:
    """A progress bar on stderr; yields `advance(done, total, **fields)` for library callbacks."""
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        TextColumn("{task.fields[note]}"),
    )
    with Progress(*columns, console=Console(stderr=True), transient=False) as bar:
        task = bar.add_task(description, total=None, note="")

        def advance(done: int, total: int, note: str = "") -> None:
            bar.update(task, completed=done, total=total, note=note)

        yield advance
