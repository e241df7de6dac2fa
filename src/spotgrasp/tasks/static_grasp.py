"""The stationary grasp: Spot stands still; perceive, plan, reach, close, lift, hold.

Description: a state machine over the robot. Perception is an input (a `Perceiver`: a callable
that renders what it needs through the world's cameras and returns an `ObjectEstimate`, or a
failure reason "not_detected" / "no_depth"), so any detector and localiser plug in.
Randomisations: those of the scene (seed, depth noise).
Success conditions: by physics only (tasks/outcome.py): the target rises >= 0.10 m and stays
there >= 1 s, held by the fingers' friction.
Recoveries (the report's flowchart): a failed perception is retried (re-detect); a missed or
slipped grasp re-perceives (the object may have moved) and re-plans; a failed plan re-plans with
new IK seeds; all within `max_attempts`. "unreachable" ends the run: Spot does not walk here.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from spotgrasp.config import SceneConfig
from spotgrasp.planning import ik
from spotgrasp.planning.grasp_plan import GraspPlan, GraspPlanner, PlanFailure
from spotgrasp.planning.grasps import ObjectEstimate
from spotgrasp.record import Recorder
from spotgrasp.sim.kinematics import load_arm_chain
from spotgrasp.sim.robot import ArmTrajectory
from spotgrasp.sim.world import World
from spotgrasp.tasks.outcome import HOLD_SUCCESS, LiftWatch
from spotgrasp.tasks.run_log import RunLogger

log = logging.getLogger(__name__)

Perceiver = Callable[[World], ObjectEstimate | str]

GRIP_FORCE = 40.0  # N: sinks the pads ~1 cm into the plush; 100 N pops rigid hulls out (FACTS §3)
CLOSE_TIME = 1.0  # s for the fingers to close (0.085 m at 0.15 m/s takes 0.57 s, FACTS §1)
SETTLE = 0.3  # s after each arm move for the tracking to settle
HOLD_MAX = 2.5  # s of holding at most while waiting for the 1 s hold
MISSED_OPENING = 0.01  # m: fingers closer than this hold nothing (the robot's own sensing)
COLLISION_ERROR = 0.2  # rad of tracking error: something blocks the arm
LOG_EVERY = 12  # physics steps between logged poses (20 Hz at 240 Hz physics)
MAX_ATTEMPTS = 3
RETRIED = (
    "not_detected",
    "no_depth",
    "planning_failed",
    "collision",
    "grasp_missed",
    "grasp_slipped",
)


@dataclass(frozen=True)
class StaticGraspResult:
    success: bool
    failure: str | None
    grasp_time_s: float | None  # simulated, first detection to the end of the lift
    lift_height_m: float
    attempts: int
    generator: str
    planning_time_s: float | None  # wall time of the last plan
    recording: str | None = None

    def to_json(self) -> dict:
        return {
            "success": self.success,
            "strategy": "static",
            "grasp_time_s": self.grasp_time_s,
            "lift_height_m": round(self.lift_height_m, 4),
            "failure": self.failure,
            "recording": self.recording,
            "attempts": self.attempts,
            "grasp_generator": self.generator,
            "planning_time_s": self.planning_time_s,
        }


class StaticGrasp:
    """One stationary grasp in an existing world."""

    def __init__(
        self,
        world: World,
        perceiver: Perceiver,
        *,
        recorder: Recorder,
        generator: str = "pose_aware",
        max_attempts: int = MAX_ATTEMPTS,
        grip_force: float = GRIP_FORCE,
    ):
        self.world = world
        self.perceiver = perceiver
        self.recorder = recorder
        self.run_log = RunLogger(world, recorder)
        self.generator = generator
        self.max_attempts = max_attempts
        self.grip_force = grip_force
        self.target = world.scene.target
        limits = ik.planning_limits(world.robot.arm_limits)
        self.planner = GraspPlanner(load_arm_chain(), limits, seed=world.scene.seed)
        self._lifted_at = 0.0

    def close(self) -> None:
        self.planner.close()

    def run(self) -> StaticGraspResult:
        self.run_log.log_setup(cameras=("wrist", "spot_left", "spot_right"))
        first_seen: float | None = None
        failure: str | None = None
        planning_time = None
        height = 0.0
        attempts = 0
        while attempts < self.max_attempts:
            attempts += 1
            estimate = self.perceiver(self.world)
            if isinstance(estimate, str):
                failure = estimate
                self._wait(SETTLE)
                continue
            first_seen = self.world.time if first_seen is None else first_seen
            self.recorder.log_estimate(
                self.target, position=estimate.position, covariance=estimate.covariance
            )
            plan = self.planner.plan(
                estimate,
                base=self.world.robot.base_pose(),
                q_now=self.world.robot.arm_positions(),
                generator=self.generator,
            )
            planning_time = plan.planning_time_s
            if isinstance(plan, PlanFailure):
                failure = plan.reason
                if plan.reason == "unreachable":
                    break
                continue
            self.recorder.log_grasp(plan.candidate.pose)
            self.recorder.log_ee_path(plan.ee_path)
            failure, height, retry = self._execute(plan)
            if failure is None:
                return self._result(True, None, first_seen, height, attempts, planning_time)
            if not retry or failure not in RETRIED:
                break
        return self._result(False, failure, first_seen, height, attempts, planning_time)

    def _result(self, success, failure, first_seen, height, attempts, planning_time):
        elapsed = None if first_seen is None or not success else self._lifted_at - first_seen
        return StaticGraspResult(
            success,
            failure,
            elapsed,
            height,
            attempts,
            self.generator,
            planning_time,
            str(self.recorder.path) if self.recorder.path else None,
        )

    # --- execution ------------------------------------------------------------------------
    def _execute(self, plan: GraspPlan) -> tuple[str | None, float, bool]:
        """Reach, close, lift and hold: the failure reason (None on success), the lift height,
        and whether the robot, by its own sensing, sees a reason to try again."""
        robot = self.world.robot
        robot.open_gripper()
        if not self._track(plan.transit):
            self._back_off(plan)
            return "collision", 0.0, True
        plan = self._refine(plan)
        if not self._track(plan.approach):
            self._back_off(plan)
            return "collision", 0.0, True
        robot.close_gripper(self.grip_force)
        self._wait(CLOSE_TIME)
        watch = LiftWatch.start(self.world, self.target)
        self._track(plan.lift, watch=watch, check_collision=False)
        self._lifted_at = self.world.time
        end = self.world.time + HOLD_MAX
        while self.world.time < end and watch.held_for < HOLD_SUCCESS:
            self._step(watch)
        height = watch.height()
        # The robot decides by its own sensing whether to try again; the reason is scored by
        # physics either way.
        if robot.gripper_opening() >= MISSED_OPENING:
            return watch.failure(), height, False
        reason = watch.failure() or "grasp_missed"
        self._back_off(plan)
        return reason, height, True

    def _refine(self, plan: GraspPlan) -> GraspPlan:
        """Look again from the pre-grasp, where the wrist camera sees the object from above.

        Spot's body cameras see only the object's front, which biases its centre towards them by
        up to half its depth; from above both sides of the part to grasp are in view (the real
        Spot Arm's gaze step does the same). A failed look or plan keeps the first plan.
        """
        estimate = self.perceiver(self.world)
        if isinstance(estimate, str):
            return plan
        self.recorder.log_estimate(
            self.target, position=estimate.position, covariance=estimate.covariance
        )
        start = plan.transit.positions[0]
        refined = self.planner.plan(
            estimate,
            base=self.world.robot.base_pose(),
            q_now=self.world.robot.arm_positions(),
            generator=self.generator,
        )
        if isinstance(refined, PlanFailure) or not self._track(refined.transit):
            return plan
        self.recorder.log_grasp(refined.candidate.pose)
        # keep the first transit's start: a retry backs off to where the run began
        return replace(
            refined, transit=ArmTrajectory(np.array([0.0, 1.0]), np.stack([start, start]))
        )

    def _back_off(self, plan: GraspPlan) -> None:
        """Open and return to the start of the transit, so a retry starts from a known pose."""
        self.world.robot.open_gripper()
        self._wait(CLOSE_TIME)
        self.world.robot.move_arm_to(plan.transit.positions[0])
        while not self.world.robot.arm_done():
            self._step()
        self._wait(SETTLE)

    def _track(
        self,
        trajectory: ArmTrajectory,
        *,
        watch: LiftWatch | None = None,
        check_collision: bool = True,
    ) -> bool:
        """Follow a trajectory; False if the arm falls far behind (it is blocked)."""
        robot = self.world.robot
        robot.command_arm(trajectory)
        started = self.world.time
        while not robot.arm_done():
            self._step(watch)
            wanted, _ = trajectory.sample(self.world.time - started)
            if check_collision and np.max(np.abs(robot.arm_positions() - wanted)) > COLLISION_ERROR:
                return False
        self._wait(SETTLE, watch)
        return True

    def _wait(self, seconds: float, watch: LiftWatch | None = None) -> None:
        end = self.world.time + seconds
        while self.world.time < end:
            self._step(watch)

    def _step(self, watch: LiftWatch | None = None) -> None:
        if self.world.sim.steps % LOG_EVERY == 0:
            self.run_log.log_step()
        self.world.step()
        if watch is not None:
            watch.update()


def run_static_grasp(
    scene: SceneConfig,
    *,
    perceiver: Perceiver,
    recorder: Recorder,
    generator: str = "pose_aware",
    max_attempts: int = MAX_ATTEMPTS,
) -> StaticGraspResult:
    """`spotgrasp grasp-static`: build the scene and run one stationary grasp."""
    with World(scene) as world:
        task = StaticGrasp(
            world, perceiver, recorder=recorder, generator=generator, max_attempts=max_attempts
        )
        try:
            return task.run()
        finally:
            task.close()
