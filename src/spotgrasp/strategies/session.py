"""What the three strategies share: one run's robot, executor, planner, fused track and clock,
the first look for the target, walking to a goal, and the result a strategy reports.

No ground truth: the world's judge scores the run outside every strategy (spotgrasp/verdict.py,
run by strategies/drive.py). grasp_time_s runs from the exposure of the first frame the target
was detected in to the end of the lift, on the simulated clock, which charges every look, plan
and command its latency (tasks/compute.py); `phases` splits it. The first look's poses and the
search's steps are the session's, the same for every strategy; each strategy's own tuning is its
preset (strategies/sequential.py, two_stage.py, continuous.py).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial

import numpy as np

from spotgrasp.config import SceneConfig
from spotgrasp.faults import FaultPlan
from spotgrasp.geometry import SE2
from spotgrasp.perception.localisation.fusion import ObjectTrack
from spotgrasp.perception.maps.obstacles import ObstacleMap
from spotgrasp.perception.types import DetectFn
from spotgrasp.planning import ik
from spotgrasp.planning.base import (
    STANDOFF,
    base_goal,
    reachable_goal,
)
from spotgrasp.planning.grasp_plan import GraspPlanner
from spotgrasp.planning.grasps import ObjectEstimate
from spotgrasp.planning.pace import STILL_SPEED, STILL_TURN
from spotgrasp.record import Recorder
from spotgrasp.robot import (
    LOOK_CLOSE_POSE,
    LOOK_FAR_POSE,
    LOOK_NEAR_POSE,
    LOOK_POSE,
    BaseStatus,
    CameraName,
    Robot,
    load_arm_chain,
)
from spotgrasp.tasks.execution import Executor
from spotgrasp.tasks.perceive import DetectingPerceiver
from spotgrasp.tasks.run_log import RunLog
from spotgrasp.tasks.static_grasp import StaticGrasp, StaticGraspResult
from spotgrasp.verdict import Verdict

# The first look: from the arm's pose as it is, then the look pose, then pitched up for far
# objects; where none saw the object at all, down at the grasp region and in front of the nose
# for one already near (the look pose sees the floor from 1.54 m: a bear 0.9 m ahead went
# "not_detected"), before the run ends "not_detected".
FIRST_LOOKS = (None, LOOK_POSE, LOOK_FAR_POSE)
NEAR_LOOKS = (LOOK_NEAR_POSE, LOOK_CLOSE_POSE)
# Where every look found nothing to localise, Spot steps ahead and looks again, up to
# SEARCH_STEPS times: a bear hidden or too small to detect from afar (the wide family's brown
# floor hid bears 3.7-3.9 m away from the wrist detector) may show from nearer. A step stays
# inside the floor the look pose saw (from 1.54 m ahead) and the near looks saw empty.
SEARCH_STEPS = 2
SEARCH_STEP = 1.25  # m
SEARCH_LOOKS = (LOOK_POSE, LOOK_FAR_POSE)  # the far looks after a step (the arm is not as it was)
LOOK_PAUSE = 0.2  # s between looks from one pose (one camera period)
DEPTH_STANDOFF = 2.5  # m: well inside the wrist depth sensor's 4 m range (FACTS §1)
WALK_TIMEOUT = 30.0  # s of simulated walking before giving up
# Spot standing NEAR its goal this long has arrived where it can: its obstacle avoidance holds it
# off the goal (development seed 0, scene 13: 7 cm short beside a box, NEAR for 30 s, then
# "base_timeout" for both stop-and-go strategies)
HELD_TIME = 1.0  # s


def standing_still(robot: Robot) -> bool:
    """Spot neither walks nor turns."""
    velocity = robot.base_velocity_odom()
    return bool(np.linalg.norm(velocity[:2]) < STILL_SPEED and abs(velocity[2]) < STILL_TURN)


@dataclass
class PhaseClock:
    """Simulated seconds spent in each phase of a run, in the order first entered; `on_enter`
    hears of each phase as it starts (the recording's phase events)."""

    robot: Robot
    on_enter: Callable[[str], None] = lambda name: None
    phases: dict[str, float] = field(default_factory=dict)
    _current: str | None = None
    _since: float = 0.0

    def enter(self, name: str) -> None:
        now = self.robot.time
        if self._current is not None:
            self.phases[self._current] = self.phases.get(self._current, 0.0) + now - self._since
        self._current, self._since = name, now
        self.on_enter(name)

    def split(self) -> dict[str, float]:
        self.enter("done")
        return {k: round(v, 3) for k, v in self.phases.items() if k != "done"}


@dataclass(frozen=True)
class DynamicGraspResult:
    success: bool
    strategy: str
    failure: str | None
    grasp_time_s: float | None
    phases: dict[str, float]
    base_goal: SE2 | None
    base_error_m: float | None  # where Spot stopped vs the goal it was sent to (odometry)
    attempts: int
    generator: str
    compute_profile: str  # what compute cost on the clock (tasks/compute.py)
    compute_scale: float
    recording: str | None = None
    # the world's judge's (tasks/outcome.py `judged`)
    lift_height_m: float = 0.0
    moved_m: dict[str, float] = field(default_factory=dict)  # how far each other object moved
    judge: Verdict | None = None
    faults: dict[str, dict] = field(default_factory=dict)  # what struck (FaultPlan.summary)

    def to_json(self) -> dict:
        goal = self.base_goal
        return {
            "success": self.success,
            "strategy": self.strategy,
            "grasp_time_s": None if self.grasp_time_s is None else round(self.grasp_time_s, 3),
            "lift_height_m": round(self.lift_height_m, 4),
            "failure": self.failure,
            "recording": self.recording,
            "phases": self.phases,
            "base_goal": None if goal is None else {"x": goal.x, "y": goal.y, "yaw": goal.yaw},
            "base_error_m": None if self.base_error_m is None else round(self.base_error_m, 4),
            "attempts": self.attempts,
            "grasp_generator": self.generator,
            "compute_profile": self.compute_profile,
            "compute_scale": self.compute_scale,
            "moved_m": self.moved_m,
            "base_speed_at_close_mps": (
                None if self.judge is None else self.judge.base_speed_at_close_mps
            ),
            "judge": None if self.judge is None else self.judge.to_json(),
            "faults": self.faults,
        }


class Session:
    """One run of a strategy: the robot, its executor, the planner, the track and the first
    look. `standoff` is the two-stage strategy's (the report's stand-off, `--standoff`);
    `faults` strike its executor's commands and charges (spotgrasp/faults.py)."""

    def __init__(
        self,
        robot: Robot,
        detect: DetectFn,
        *,
        scene: SceneConfig,
        recorder: Recorder,
        run_log: RunLog,
        strategy: str,
        generator: str = "pose_aware",
        standoff: float = STANDOFF,
        faults: FaultPlan | None = None,
    ):
        self.robot = robot
        self.scene = scene
        self.detect = detect
        self.recorder = recorder
        self.strategy = strategy
        self.generator = generator
        self.standoff = standoff
        self.executor = Executor(robot, scene.compute, run_log, faults)
        self.clock = PhaseClock(robot, on_enter=run_log.log_phase)
        self.chain = load_arm_chain()
        self.limits = ik.planning_limits(robot.arm_limits)
        self.obstacles = ObstacleMap(on_update=self._keep_clear)  # what else its cameras see
        self.planner = GraspPlanner(
            self.chain, self.limits, seed=scene.seed, obstacles=self.obstacles
        )
        self.track = ObjectTrack(scene.target_object.object_class, None)
        self.first_seen: float | None = None
        self.goal: SE2 | None = None

    def close(self) -> None:
        self.planner.close()

    def _keep_clear(self, obstacles: ObstacleMap) -> None:
        """Tell Spot's own obstacle avoidance what its cameras now perceive besides the target:
        a command like any other, arriving after its latency."""
        target = self.track.position if self.track.initialised else None
        keepouts = obstacles.keepouts(target=target)
        self.executor.send("spot", partial(self.robot.keep_clear_of, keepouts))

    def perceiver(
        self, cameras: Sequence[CameraName], *, search: bool = False
    ) -> DetectingPerceiver:
        return DetectingPerceiver(
            self.detect,
            recorder=self.recorder,
            cameras=cameras,
            search=search,
            executor=self.executor,
            obstacles=self.obstacles,
        )

    def first_look(self) -> ObjectEstimate | str:
        """Find the target with the wrist camera from where Spot stands (the far view), fusing
        into the run's track. "no_depth" with an initialised track means it was seen beyond the
        depth sensor's range: its floor-ray position is known. It searches each view (tiles at
        twice the pixel scale): at 4-5 m a bear is a few dozen pixels. Where nothing was
        localised, Spot steps ahead and looks again (SEARCH_STEPS); the grasp time starts at
        the first detection, wherever that was."""
        self.clock.enter("detect")
        estimate = self._look_around(FIRST_LOOKS)
        for _ in range(SEARCH_STEPS):
            if self.track.initialised:
                break
            self.clock.enter("search")
            if not self.walk(self.robot.base_pose().compose(SE2(SEARCH_STEP, 0.0, 0.0))):
                break
            self.clock.enter("detect")
            estimate = self._look_around(SEARCH_LOOKS)
        return estimate

    def _look_around(self, far: Sequence[tuple[float, ...] | None]) -> ObjectEstimate | str:
        """Looks from the `far` poses, then, where nothing was localised, the near ones."""
        estimate = self._look_from(far)
        if isinstance(estimate, str) and not self.track.initialised:
            estimate = self._look_from(NEAR_LOOKS)
        return estimate

    def _look_from(self, poses: Sequence[tuple[float, ...] | None]) -> ObjectEstimate | str:
        """A searching wrist look from each arm pose in turn (None: as it is) until one gives
        an estimate; the last look's reason otherwise."""
        look = self.perceiver(("wrist",), search=True)
        track = self.track
        estimate: ObjectEstimate | str = "not_detected"
        for pose in poses:
            if pose is not None and not np.allclose(self.robot.arm_positions(), pose, atol=0.01):
                self.executor.move_arm_to(pose)
            exposed_at = self.robot.time
            estimate = look.estimate(track, seen=look.observe(self.robot, track))
            if track.initialised and self.first_seen is None:
                self.first_seen = exposed_at
            if not isinstance(estimate, str):
                self.recorder.log_estimate(
                    self.scene.target, position=track.position, covariance=track.covariance
                )
                return estimate
            self.executor.wait(LOOK_PAUSE)
        return estimate

    def look_from_nearer(self, estimate: ObjectEstimate | str) -> ObjectEstimate | str:
        """Seen beyond the depth sensor's range: walk to within it along the floor ray, arm
        still, and look again (the stop-and-go strategies do this; continuous looks on the
        move)."""
        if estimate != "no_depth" or not self.track.initialised:
            return estimate
        self.clock.enter("walk")
        base = self.robot.base_pose()
        if not self.walk(base_goal(base, self.track.position[:2], standoff=DEPTH_STANDOFF)):
            return "base_timeout"
        return self.first_look()

    def walk(self, goal: SE2) -> bool:
        """Send a goal and step until Spot stands at it (as it believes), or stands held near it
        (HELD_TIME); False on timeout."""
        robot = self.robot
        self.goal = goal
        self.recorder.log_base_goal(goal.to_pose(0.0))
        self.executor.command("spot", lambda: robot.command_base_goal(goal))
        end = self.robot.time + WALK_TIMEOUT
        held_since: float | None = None
        while self.robot.time < end:
            self.executor.step()
            arm_done = robot.arm_done() and not self.executor.in_flight("arm")
            status = robot.base_status()
            held = status == BaseStatus.NEAR and standing_still(robot)
            held_since = (held_since or robot.time) if held else None
            arrived = status == BaseStatus.AT or (held and robot.time - held_since >= HELD_TIME)
            if arrived and arm_done:
                return True
        return False

    def reachable_goal(self, estimate: ObjectEstimate) -> SE2 | None:
        """Where Spot can grasp from (planning/base.py), usable after its cost: Spot stands."""
        robot = self.robot
        goal, seconds = self.executor.compute.run_search(
            self.planner.work,
            lambda: reachable_goal(
                self.planner,
                estimate,
                robot.base_pose(),
                robot.arm_positions(),
                generator=self.generator,
            ),
        )
        self.executor.think(seconds)
        return goal

    def base_error(self) -> float | None:
        if self.goal is None:
            return None
        pose = self.robot.base_pose()
        return math.hypot(pose.x - self.goal.x, pose.y - self.goal.y)

    def finish(
        self,
        failure: str | None,
        *,
        grasp_time: float | None = None,
        attempts: int = 1,
    ) -> DynamicGraspResult:
        """The run's result as the strategy reports it (no failure: it claims success), with
        `grasp_time` to the end of its last lift, or else to the run's end; the world's judge
        decides it (tasks/outcome.py `judged`), and may see held a bear whose strategy gave up
        (seed 20261225, scene 109: two-stage's gripper carried the bear up 0.70 m)."""
        if failure is not None:
            self.executor.run_log.log_failure(failure)
        if grasp_time is None and self.first_seen is not None:
            grasp_time = self.robot.time - self.first_seen
        return DynamicGraspResult(
            success=failure is None,
            strategy=self.strategy,
            failure=failure,
            grasp_time_s=grasp_time,
            phases=self.clock.split(),
            base_goal=self.goal,
            base_error_m=self.base_error(),
            attempts=attempts,
            generator=self.generator,
            compute_profile=self.executor.compute.profile,
            compute_scale=self.executor.compute.scale,
            recording=str(self.recorder.path) if self.recorder.path else None,
        )

    def finish_static(self, static: StaticGraspResult) -> DynamicGraspResult:
        """A stationary grasp ended the run: its outcome, on the run's clock."""
        return self.finish(
            None if static.success else static.failure,
            grasp_time=static.grasp_time_s,
            attempts=static.attempts,
        )

    def grasp_from_here(self, cameras: Sequence[CameraName]) -> StaticGraspResult:
        """The stationary grasp where Spot stands, on the run's clock and executor."""
        self.clock.enter("grasp")
        task = StaticGrasp(
            self.robot,
            self.perceiver(cameras),
            scene=self.scene,
            recorder=self.recorder,
            executor=self.executor,
            generator=self.generator,
        )
        try:
            return task.run(first_seen=self.first_seen)
        finally:
            task.close()
