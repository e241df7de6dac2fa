"""The strategies by name, and one run of one, judged by the world."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from spotgrasp.config import SceneConfig
from spotgrasp.faults import FaultPlan
from spotgrasp.perception.types import DetectFn
from spotgrasp.planning.base import STANDOFF
from spotgrasp.record import Recorder
from spotgrasp.robot import CAMERA_NAMES, Robot, RobotLost, SimDiverged
from spotgrasp.strategies import STRATEGIES
from spotgrasp.strategies.continuous import run_continuous
from spotgrasp.strategies.sequential import run_sequential
from spotgrasp.strategies.session import DynamicGraspResult, Session
from spotgrasp.strategies.two_stage import run_two_stage
from spotgrasp.tasks.outcome import Judge, judged
from spotgrasp.tasks.run_log import RunLog

RUNNERS: dict[str, Callable[[Session], DynamicGraspResult]] = dict(
    zip(STRATEGIES, (run_sequential, run_two_stage, run_continuous), strict=True)
)


def drive_dynamic_grasp(
    robot: Robot,
    *,
    scene: SceneConfig,
    judge: Judge,
    run_log: RunLog,
    strategy: str,
    detect: DetectFn,
    recorder: Recorder,
    generator: str = "pose_aware",
    standoff: float = STANDOFF,
    faults: FaultPlan | None = None,
) -> DynamicGraspResult:
    """Run one strategy on any robot standing in `scene` (simulated, or Spot over its SDK);
    `judge` decides its outcome. `faults`: the run's plan of faults, shared with the world that
    enacts the others (by default the scene's, from now); they strike the detector and the
    executor, unknown to the strategy, and the result says what struck."""
    if faults is None:
        faults = FaultPlan(scene.faults, scene.seed)
        faults.begin(robot.time)
    session = Session(
        robot,
        faults.blind(detect, scene.target_object.object_class),
        scene=scene,
        recorder=recorder,
        run_log=run_log,
        strategy=strategy,
        generator=generator,
        standoff=standoff,
        faults=faults,
    )
    run_log.log_setup(cameras=CAMERA_NAMES)
    try:
        result = RUNNERS[strategy](session)
    except SimDiverged:
        result = session.finish("sim_diverged")
    except RobotLost as lost:
        result = session.finish(lost.reason)
    finally:
        session.close()
    outcome = replace(judged(result, judge, session.executor.step), faults=faults.summary())
    if outcome.failure not in (None, result.failure):
        run_log.log_failure(outcome.failure)
    run_log.log_outcome(outcome.to_json())
    return outcome
