"""The commands that run a scene in this process (`scene`, `localise`, `plan`, `grasp-static`,
`grasp-dynamic`) and the benchmarks' trials: each builds the scene's world, hands the task its
`SimulatedRobot`, the world as the judge and a run logger on the recorder, and closes the world
when the task is done."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator

from spotgrasp.config import SceneConfig
from spotgrasp.faults import check_in_process
from spotgrasp.geometry import SE2
from spotgrasp.inprocess.run_logger import RunLogger
from spotgrasp.perception.localisation.fusion import FusionConfig
from spotgrasp.perception.localisation.localise import LocaliserConfig
from spotgrasp.perception.types import BoxSource, DetectFn
from spotgrasp.planning.base import STANDOFF
from spotgrasp.record import Recorder
from spotgrasp.sim.simulated import SimulatedRobot
from spotgrasp.sim.world import World
from spotgrasp.strategies.drive import drive_dynamic_grasp
from spotgrasp.strategies.session import DynamicGraspResult
from spotgrasp.tasks.localise import cameras_for, localise_target
from spotgrasp.tasks.plan_only import plan_from_here
from spotgrasp.tasks.scene_tour import TourResult, tour_scene
from spotgrasp.tasks.static_grasp import (
    MAX_ATTEMPTS,
    Perceiver,
    StaticGraspResult,
    drive_static_grasp,
)


@contextlib.contextmanager
def simulated(
    scene: SceneConfig, recorder: Recorder
) -> Iterator[tuple[World, SimulatedRobot, RunLogger]]:
    """The scene's world (a task's judge), the robot it drives, and the run logger on
    `recorder`; the world closes when the task is done."""
    with World(scene) as world:
        yield world, SimulatedRobot(world), RunLogger(world, recorder)


def run_scene_tour(
    scene: SceneConfig, *, duration: float, recorder: Recorder, goal: SE2 | None = None
) -> TourResult:
    """`spotgrasp scene`: build the scene, walk to `goal` (default: 1 m ahead) moving the arm,
    render every camera at its rate, record."""
    started = time.perf_counter()
    with simulated(scene, recorder) as (world, robot, run_log):
        return tour_scene(
            robot,
            scene=scene,
            run_log=run_log,
            recorder=recorder,
            duration=duration,
            renderer=world.sim.renderer,
            setup_started=started,
            goal=goal,
        )


def run_localise(
    scene: SceneConfig,
    *,
    camera: str,
    frames: int,
    recorder: Recorder,
    boxes: BoxSource,
    localiser: LocaliserConfig | None = None,
    fusion: FusionConfig | None = None,
) -> dict:
    """`spotgrasp localise`: the scene's target from `frames` frames of each chosen camera
    (`wrist`, `spot_left`, `spot_right` or `all`); a JSON-able dict."""
    cameras = cameras_for(camera)
    with simulated(scene, recorder) as (world, robot, run_log):
        result = localise_target(
            robot,
            scene=scene,
            judge=world,
            run_log=run_log,
            recorder=recorder,
            detect=boxes.make(world),
            cameras=cameras,
            frames=frames,
            masks=boxes.needs_masks,
            localiser=localiser,
            fusion=fusion,
        )
        return {"camera": camera, "detector": boxes.name, "renderer": world.sim.renderer, **result}


def plan_scene(
    scene: SceneConfig, *, perceiver: Perceiver, recorder: Recorder, generator: str = "pose_aware"
) -> dict:
    """`spotgrasp plan`: perceive, choose the grasp and plan the arm where Spot stands (and the
    base goal when out of reach), executing nothing."""
    with simulated(scene, recorder) as (_, robot, run_log):
        return plan_from_here(
            robot,
            scene=scene,
            perceiver=perceiver,
            run_log=run_log,
            recorder=recorder,
            generator=generator,
        )


def run_static_grasp(
    scene: SceneConfig,
    *,
    perceiver: Perceiver,
    recorder: Recorder,
    generator: str = "pose_aware",
    max_attempts: int = MAX_ATTEMPTS,
) -> StaticGraspResult:
    """`spotgrasp grasp-static`: build the scene and run one stationary grasp."""
    with simulated(scene, recorder) as (world, robot, run_log):
        return drive_static_grasp(
            robot,
            scene=scene,
            judge=world,
            run_log=run_log,
            perceiver=perceiver,
            recorder=recorder,
            generator=generator,
            max_attempts=max_attempts,
        )


def run_dynamic_grasp(
    scene: SceneConfig,
    *,
    strategy: str,
    detect: DetectFn,
    recorder: Recorder,
    generator: str = "pose_aware",
    standoff: float = STANDOFF,
) -> DynamicGraspResult:
    """`spotgrasp grasp-dynamic`: build the scene and run one strategy in-process."""
    check_in_process(scene.faults)
    with simulated(scene, recorder) as (world, robot, run_log):
        return drive_dynamic_grasp(
            robot,
            scene=scene,
            judge=world,
            run_log=run_log,
            strategy=strategy,
            detect=detect,
            recorder=recorder,
            generator=generator,
            standoff=standoff,
            faults=world.faults,
        )
