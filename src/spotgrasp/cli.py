"""The `spotgrasp` command line: thin commands over the library.

Each command parses its options, loads the scene, calls one library function and prints. Heavy
libraries are imported inside the commands so that `--help` stays fast. Bad input is one line on
stderr and exit code 2; with `--json` stdout holds exactly one JSON object.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Annotated, Any

import typer

app = typer.Typer(
    name="spotgrasp",
    help="Dynamic grasping with a simulated Spot + Kinova Gen3.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)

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


@app.callback()
def spotgrasp() -> None:
    """Dynamic grasping with a simulated Spot + Kinova Gen3: scenes, perception, planning, grasps.

    Every command that runs a scene takes --scene FILE.yaml; --record FILE.rrd logs it to Rerun.
    """


class UsageError(Exception):
    """Bad input from the user: reported as one line, exit code 2."""


def _fail(message: str) -> typer.Exit:
    typer.echo(f"error: {message}", err=True)
    return typer.Exit(code=2)


@contextlib.contextmanager
def _native_output_to_stderr() -> Iterator[Any]:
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


def _load_scene(path: Path, seed: int | None):
    from spotgrasp.config import load_scene

    scene = load_scene(path)
    return scene if seed is None else scene.model_copy(update={"seed": seed})


def _recorder(path: Path | None, spawn: bool):
    from spotgrasp.record import Recorder

    if path is None and not spawn:
        return Recorder.disabled()
    if path is not None and path.suffix != ".rrd":
        raise UsageError(f"--record: expected a .rrd file name, got '{path}'")
    return Recorder.to_file(path or Path("spotgrasp.rrd"), spawn=spawn)


def _run(command, as_json: bool, render) -> None:
    """Run a command body with clean stdout; bad input exits 2 with one line."""
    from spotgrasp.config import ConfigError

    logging.basicConfig(level=logging.INFO, format="%(message)s", stream=sys.stderr)
    with _native_output_to_stderr() as out:
        try:
            result = command()
        except (ConfigError, UsageError) as error:
            raise _fail(str(error)) from None
        if as_json:
            out.write(json.dumps(result) + "\n")
        else:
            out.write(render(result) + "\n")


@app.command()
def scene(
    scene: SceneOption,
    duration: Annotated[
        float, typer.Option("--duration", min=0.0, max=600.0, help="Simulated seconds to run.")
    ] = 6.0,
    goal: Annotated[
        str | None,
        typer.Option("--goal", help="Walk goal 'x,y,yaw' in the odom frame (default: 1 m ahead)."),
    ] = None,
    record: RecordOption = None,
    spawn: SpawnOption = False,
    json_output: JsonOption = False,
    seed: SeedOption = None,
) -> None:
    """Build a scene, walk Spot while the arm moves home -> look, render every camera, record."""

    def command() -> dict:
        config = _load_scene(scene, seed)
        walk_goal = _parse_goal(goal)
        from spotgrasp.tasks.scene_tour import run_scene_tour

        with _recorder(record, spawn) as recorder:
            result = run_scene_tour(config, duration=duration, recorder=recorder, goal=walk_goal)
            return {**result.to_json(), "recording": str(recorder.path) if recorder.path else None}

    def render(result: dict) -> str:
        pose = result["final_pose"]
        lines = [
            f"scene {result['scene']}: {result['duration_s']:.1f} s simulated in "
            f"{result['wall_time_s']:.1f} s ({result['real_time_factor']:.2f}x real time, "
            f"{result['renderer']} renderer)",
            f"Spot ended at x={pose['x']:.3f} y={pose['y']:.3f} yaw={pose['yaw']:.3f} "
            f"({result['base_status']}, {result['goal_error_m']:.3f} m from the goal)",
            "frames: " + ", ".join(f"{k} {v}" for k, v in result["frames"].items()),
        ]
        if result["recording"]:
            lines.append(f"recording: {result['recording']}")
        return "\n".join(lines)

    _run(command, json_output, render)


def _parse_goal(text: str | None):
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


bench_app = typer.Typer(
    help="Benchmarks: write JSON and a Markdown table under --out.", no_args_is_help=True
)
app.add_typer(bench_app, name="bench")


@bench_app.command("sim")
def bench_sim(
    scene: Annotated[Path, typer.Option("--scene", help="Scene YAML file.")] = Path(
        "configs/scene.yaml"
    ),
    duration: Annotated[
        float, typer.Option("--duration", min=0.5, help="Simulated seconds per run.")
    ] = 4.0,
    out: Annotated[Path, typer.Option("--out", file_okay=False, help="Output folder.")] = Path(
        "bench/results"
    ),
    json_output: JsonOption = False,
) -> None:
    """Real-time factor with all cameras off, at 5 Hz and at 15 Hz, for each renderer."""

    def command() -> dict:
        config = _load_scene(scene, None)
        from spotgrasp.bench import bench_sim_speed, sim_speed_table, write_report

        report = bench_sim_speed(
            config, duration=duration, progress=lambda m: logging.info("bench: %s", m)
        )
        files = write_report(report, sim_speed_table(report), out, "sim_speed")
        return {**report, "files": [str(f) for f in files]}

    def render(report: dict) -> str:
        from spotgrasp.bench import sim_speed_table

        return sim_speed_table(report) + "\nwritten: " + ", ".join(report["files"])

    _run(command, json_output, render)
