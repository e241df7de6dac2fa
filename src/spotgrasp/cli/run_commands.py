"""The commands that run a scene: scene, localise, plan, grasp-static, grasp-dynamic."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from spotgrasp.cli.common import (
    CameraOption,
    GeneratorOption,
    JsonOption,
    RecordOption,
    SceneOption,
    SeedOption,
    SpawnOption,
    UsageError,
    load_scene_option,
    parse_goal,
    recorder_option,
    run_command,
)

app = typer.Typer()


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
        config = load_scene_option(scene, seed)
        walk_goal = parse_goal(goal)
        from spotgrasp.inprocess.runs import run_scene_tour

        with recorder_option(record, spawn) as recorder:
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

    run_command(command, json_output, render)


@app.command()
def localise(
    scene: SceneOption,
    camera: CameraOption = "all",
    frames: Annotated[int, typer.Option("--frames", min=1, max=200, help="Frames per camera.")] = 5,
    record: RecordOption = None,
    spawn: SpawnOption = False,
    json_output: JsonOption = False,
    seed: SeedOption = None,
) -> None:
    """Detect the target, localise it in the odom frame from each frame and fuse the frames."""

    def command() -> dict:
        config = load_scene_option(scene, seed)
        from spotgrasp.inprocess.runs import run_localise
        from spotgrasp.tasks.localise import UnknownCamera
        from spotgrasp.tasks.perceive import trained_boxes

        boxes = trained_boxes()
        try:
            with recorder_option(record, spawn) as recorder:
                result = run_localise(
                    config, camera=camera, frames=frames, recorder=recorder, boxes=boxes
                )
        except UnknownCamera as error:
            raise UsageError(str(error)) from None
        return {**result, "recording": str(record) if record else None}

    def render(result: dict) -> str:
        if result["estimate_odom"] is None:
            return f"{result['target']}: not detected by the {result['camera']} camera(s)"
        estimate = ", ".join(f"{v:.3f}" for v in result["estimate_odom"])
        truth = ", ".join(f"{v:.3f}" for v in result["truth_odom"])
        return (
            f"{result['target']}: estimate ({estimate}) ± {100 * max(result['std_m']):.1f} cm, "
            f"truth ({truth}), error {100 * result['error_m']:.1f} cm; "
            f"{result['accepted']} measurements fused, {result['rejected']} rejected "
            f"({result['detector']})"
        )

    run_command(command, json_output, render)


def perceiver(recorder):
    from spotgrasp.tasks.perceive import DetectingPerceiver, TrainedDetectors

    return DetectingPerceiver(TrainedDetectors(), recorder=recorder)


def _check_generator(generator: str) -> None:
    from spotgrasp.planning.grasps import GENERATORS

    if generator not in GENERATORS:
        raise UsageError(f"--generator: expected one of {', '.join(GENERATORS)}, got '{generator}'")


@app.command()
def plan(
    scene: SceneOption,
    generator: GeneratorOption = "pose_aware",
    record: RecordOption = None,
    spawn: SpawnOption = False,
    json_output: JsonOption = False,
    seed: SeedOption = None,
) -> None:
    """Detect, localise, choose the grasp and plan the arm (and the base goal if out of reach)."""

    def command() -> dict:
        config = load_scene_option(scene, seed)
        _check_generator(generator)
        from spotgrasp.inprocess.runs import plan_scene

        with recorder_option(record, spawn) as recorder:
            return plan_scene(
                config, perceiver=perceiver(recorder), recorder=recorder, generator=generator
            )

    def render(result: dict) -> str:
        goal = result["base_goal"]
        where = f"base goal x={goal['x']:.2f} y={goal['y']:.2f} yaw={goal['yaw']:.2f}"
        if not result["success"]:
            return f"no plan: {result['failure']} ({where})"
        grasp = result["grasp_pose"]
        return (
            f"planned in {1000 * result['planning_time_s']:.0f} ms: {grasp['label']} grasp at "
            f"{', '.join(f'{v:.3f}' for v in grasp['position'])}, {result['arm_path_joints']} "
            f"joint waypoints, {where}"
        )

    run_command(command, json_output, render)


@app.command("grasp-static")
def grasp_static(
    scene: SceneOption,
    generator: GeneratorOption = "pose_aware",
    max_attempts: Annotated[
        int, typer.Option("--max-attempts", min=1, max=10, help="Tries before giving up.")
    ] = 3,
    record: RecordOption = None,
    spawn: SpawnOption = False,
    json_output: JsonOption = False,
    seed: SeedOption = None,
) -> None:
    """Spot stands still: detect, localise, plan, reach, close, lift, hold; judged by physics."""

    def command() -> dict:
        config = load_scene_option(scene, seed)
        _check_generator(generator)
        from spotgrasp.inprocess.runs import run_static_grasp

        with recorder_option(record, spawn) as recorder:
            result = run_static_grasp(
                config,
                perceiver=perceiver(recorder),
                recorder=recorder,
                generator=generator,
                max_attempts=max_attempts,
            )
        return result.to_json()

    run_command(command, json_output, _render_grasp)


def _grasp_over_spot(
    address: str,
    cert: Path | None,
    recording: bool,
    config,
    strategy: str,
    generator: str,
    standoff: float,
) -> dict:
    """grasp-dynamic --spot: the same strategy, Spot through its SDK."""
    from spotgrasp.spot.backend import SpotAddress, parse_address
    from spotgrasp.spot.session import SpotUnavailable

    try:
        host, port = parse_address(address)
    except ValueError as error:
        raise UsageError(str(error)) from None
    if recording:
        raise UsageError(
            "--record/--spawn: a run over --spot is not recorded (its world is remote)"
        )
    if cert is not None and not cert.is_file():
        raise UsageError(f"--spot-cert: no such file '{cert}'")
    from spotgrasp.deploy import grasp_over_spot
    from spotgrasp.tasks.perceive import TrainedDetectors

    where = SpotAddress(host, port, None if cert is None else str(cert))
    try:
        result = grasp_over_spot(
            where,
            config,
            strategy=strategy,
            detect=TrainedDetectors(),
            generator=generator,
            standoff=standoff,
        )
    except SpotUnavailable as error:
        raise UsageError(str(error)) from None
    return result.to_json()


def _render_grasp(result: dict) -> str:
    if result["success"]:
        return (
            f"grasped: lifted {100 * result['lift_height_m']:.1f} cm, "
            f"{result['grasp_time_s']:.1f} s from first detection ({result['strategy']})"
        )
    return f"not grasped: {result['failure']} ({result['strategy']})"


@app.command("grasp-dynamic")
def grasp_dynamic(
    scene: SceneOption,
    strategy: Annotated[
        str, typer.Option("--strategy", help="sequential, two-stage or continuous.")
    ] = "continuous",
    generator: GeneratorOption = "pose_aware",
    standoff: Annotated[
        float,
        typer.Option(
            "--standoff", min=0.4, max=2.5, help="Two-stage: metres to stop short of the object."
        ),
    ] = 0.85,
    record: RecordOption = None,
    spawn: SpawnOption = False,
    json_output: JsonOption = False,
    seed: SeedOption = None,
    spot: Annotated[
        str | None,
        typer.Option(
            "--spot",
            help="HOST:PORT of a Spot (serve-spot's): drive it through bosdyn-client, "
            "credentials from BOSDYN_CLIENT_USERNAME / BOSDYN_CLIENT_PASSWORD.",
        ),
    ] = None,
    spot_cert: Annotated[
        Path | None,
        typer.Option("--spot-cert", help="Certificate of --spot's services (serve-spot's)."),
    ] = None,
) -> None:
    """Walk to the object and grasp it: sequential, the report's two-stage, or continuous."""

    def command() -> dict:
        from spotgrasp.strategies import STRATEGIES

        if strategy not in STRATEGIES:
            raise UsageError(
                f"--strategy: expected one of {', '.join(STRATEGIES)}, got '{strategy}'"
            )
        _check_generator(generator)
        config = load_scene_option(scene, seed)
        from spotgrasp.inprocess.runs import run_dynamic_grasp
        from spotgrasp.tasks.perceive import TrainedDetectors

        if spot is not None:
            return _grasp_over_spot(
                spot, spot_cert, record or spawn, config, strategy, generator, standoff
            )
        with recorder_option(record, spawn) as recorder:
            result = run_dynamic_grasp(
                config,
                strategy=strategy,
                detect=TrainedDetectors(),
                recorder=recorder,
                generator=generator,
                standoff=standoff,
            )
        return result.to_json()

    def render(result: dict) -> str:
        phases = ", ".join(f"{k} {v:.1f} s" for k, v in result["phases"].items())
        return f"{_render_grasp(result)}; phases: {phases}"

    run_command(command, json_output, render)
