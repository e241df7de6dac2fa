"""The `scene` command's behaviour: the quickest way to see a scene and its robot at work.

Description: Spot walks to a goal while the arm moves through its home and look poses; every camera
renders at its configured rate, and the recorder logs every step.
Randomisations: those of the scene (seed, tracking error, depth noise).
Success conditions: none; it reports where Spot ended, its status, and the simulation speed.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from spotgrasp.config import SceneConfig
from spotgrasp.geometry import SE2
from spotgrasp.record import Recorder
from spotgrasp.robot import CAMERA_NAMES, HOME_POSE, LOOK_POSE, CameraName, Robot
from spotgrasp.tasks.run_log import RunLog

DEFAULT_WALK = 1.0  # m straight ahead when no goal is given
# what the recording's outcome panel shows of a tour
OUTCOME_KEYS = ("duration_s", "steps", "goal_error_m", "base_status", "frames")


@dataclass(frozen=True)
class TourResult:
    scene: str
    duration_s: float
    steps: int
    goal: SE2
    final_pose: SE2
    base_status: str
    frames: dict[str, int]
    renderer: str
    setup_time_s: float  # building the world and letting it settle
    wall_time_s: float  # running it
    real_time_factor: float = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "real_time_factor", self.duration_s / max(self.wall_time_s, 1e-9))

    def to_json(self) -> dict:
        return {
            "scene": self.scene,
            "duration_s": self.duration_s,
            "steps": self.steps,
            "goal": vars(self.goal),
            "final_pose": vars(self.final_pose),
            "goal_error_m": math.hypot(
                self.final_pose.x - self.goal.x, self.final_pose.y - self.goal.y
            ),
            "base_status": self.base_status,
            "frames": self.frames,
            "renderer": self.renderer,
            "setup_time_s": self.setup_time_s,
            "wall_time_s": self.wall_time_s,
            "real_time_factor": self.real_time_factor,
        }


def tour_scene(
    robot: Robot,
    *,
    scene: SceneConfig,
    run_log: RunLog,
    recorder: Recorder,
    duration: float,
    renderer: str,
    setup_started: float,
    goal: SE2 | None = None,
) -> TourResult:
    """Walk to `goal` (default: 1 m ahead) moving the arm, render every camera at its rate,
    record. `renderer` renders the robot's cameras; `setup_started`: the `perf_counter` when
    building the robot began (the result's setup time runs from it)."""
    start = robot.base_pose()
    goal = goal or start.compose(SE2(DEFAULT_WALK, 0.0, 0.0))
    run_log.log_setup(cameras=CAMERA_NAMES)
    recorder.log_base_goal(goal.to_pose())
    rates = {name: getattr(scene.cameras, name) for name in CAMERA_NAMES}
    next_frame = {name: robot.time for name in CAMERA_NAMES if rates[name] > 0}
    frames = dict.fromkeys(next_frame, 0)
    robot.command_base_goal(goal)
    arm_moves = [HOME_POSE, LOOK_POSE]
    running = time.perf_counter()
    end = robot.time + duration
    while robot.time < end:
        if arm_moves and robot.arm_done():
            robot.move_arm_to(arm_moves.pop(0))
        for name in _due(next_frame, robot.time):
            run_log.log_frame(robot.capture(name))
            frames[name] += 1
            next_frame[name] += 1.0 / rates[name]
        run_log.log_step()  # after the frames: it renders only those not rendered here
        robot.step()
    result = TourResult(
        scene=scene.name,
        duration_s=duration,
        steps=robot.steps,
        goal=goal,
        final_pose=robot.base_pose(),
        base_status=robot.base_status().value,
        frames=frames,
        renderer=renderer,
        setup_time_s=running - setup_started,
        wall_time_s=time.perf_counter() - running,
    )
    run_log.log_outcome({k: v for k, v in result.to_json().items() if k in OUTCOME_KEYS})
    return result


def _due(next_frame: dict[CameraName, float], now: float) -> list[CameraName]:
    return [name for name, when in next_frame.items() if when <= now + 1e-9]
