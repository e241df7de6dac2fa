"""The stationary grasp: Spot stands still; perceive, plan, reach, close, lift, hold.

Description: a state machine over the robot. Perception is an input (a `Perceiver`: a callable
that renders what it needs through the robot's cameras and returns an `ObjectEstimate`, or a
failure reason "not_detected" / "no_depth"), so any detector and localiser plug in.
Randomisations: those of the scene (seed, depth noise).
Success conditions: the world's judge's, from physics alone (spotgrasp/verdict.py): the
target's lowest point rises >= 0.10 m above where it rested and stays there >= 1 s, touched by
the hand alone; what the strategy reports is only its claim (tasks/outcome.py `judged`).
Recoveries (the report's flowchart): a failed perception is retried (re-detect); a missed or
slipped grasp re-perceives (the object may have moved) and re-plans; a failed plan re-plans with
new IK seeds; all within `max_attempts`. "unreachable" ends the run: Spot does not walk here.
Compute is charged on the clock (tasks/compute.py): Spot stands and the arm holds while a look
or a plan is computed, and commands reach the arm after their latency.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import partial

import numpy as np

from spotgrasp.config import SceneConfig
from spotgrasp.perception.maps.obstacles import ObstacleMap
from spotgrasp.planning import ik
from spotgrasp.planning.grasp_plan import GraspPlan, GraspPlanner, PlanFailure
from spotgrasp.planning.grasps import ObjectEstimate
from spotgrasp.record import Recorder
from spotgrasp.robot import (
    CAMERA_NAMES,
    LOOK_CLOSE_POSE,
    LOOK_NEAR_POSE,
    LOOK_POSE,
    ArmTrajectory,
    Robot,
    load_arm_chain,
)
from spotgrasp.tasks.execution import Executor, FingerWatch
from spotgrasp.tasks.outcome import Judge, judged
from spotgrasp.tasks.perceive import DetectingPerceiver
from spotgrasp.tasks.run_log import RunLog
from spotgrasp.verdict import Verdict

log = logging.getLogger(__name__)

# the robot to look with and the class of the target to look for
Perceiver = Callable[[Robot, str], ObjectEstimate | str]

GRIP_FORCE = 40.0  # N: sinks the pads ~1 cm into the plush; 100 N pops rigid hulls out (FACTS §3)
CLOSE_TIME = 1.0  # s at most for the fingers to close or open (0.085 m at 0.15 m/s: 0.57 s)
# s the arm holds the object up after the lift before it reports: the 1 s that success asks
# (DESIGN §1) and a margin; the target passes 0.10 m during the lift. The world's judge watches
# on where the hold is still undecided (tasks/outcome.py `judged`).
HOLD_TIME = 1.2
MISSED_OPENING = 0.01  # m: fingers closer than this hold nothing (the robot's own sensing)
MAX_ATTEMPTS = 3
# Where the wrist camera looks when perception fails: the near view (the grasp region, 0.6-1.2 m
# ahead), the close view (in front of the nose), the near view turned 57 deg to each side (beside
# Spot's front legs, back to its hips, where the front cameras see nothing; checked against the
# segmentation mask), then the far view.
SIDE_TURN = 1.0  # rad of joint_1
LOOK_AROUND = (
    LOOK_NEAR_POSE,
    LOOK_CLOSE_POSE,
    (-SIDE_TURN, *LOOK_NEAR_POSE[1:]),
    (SIDE_TURN, *LOOK_NEAR_POSE[1:]),
    LOOK_POSE,
)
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
    attempts: int
    generator: str
    planning_time_s: float | None  # wall time of the last plan
    compute_profile: str  # what compute cost on the clock (tasks/compute.py)
    compute_scale: float
    recording: str | None = None
    # the world's judge's (tasks/outcome.py `judged`)
    lift_height_m: float = 0.0
    moved_m: dict[str, float] = field(default_factory=dict)  # how far each other object moved
    judge: Verdict | None = None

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
            "compute_profile": self.compute_profile,
            "compute_scale": self.compute_scale,
            "moved_m": self.moved_m,
            "judge": None if self.judge is None else self.judge.to_json(),
        }


class StaticGrasp:
    """One stationary grasp by a robot standing in a scene, by its own sensing alone (the
    world's judge scores it afterwards: `drive_static_grasp`)."""

    def __init__(
        self,
        robot: Robot,
        perceiver: Perceiver,
        *,
        scene: SceneConfig,
        recorder: Recorder,
        executor: Executor,
        generator: str = "pose_aware",
        max_attempts: int = MAX_ATTEMPTS,
        grip_force: float = GRIP_FORCE,
    ):
        self.robot = robot
        self.recorder = recorder
        self.executor = executor
        obstacles = None
        if isinstance(perceiver, DetectingPerceiver):  # stand-ins in tests are free
            obstacles = perceiver.obstacles or ObstacleMap()
            perceiver = perceiver.charged_on(self.executor, obstacles=obstacles)
        self.perceiver = perceiver
        self.generator = generator
        self.max_attempts = max_attempts
        self.grip_force = grip_force
        self.target = scene.target
        self.target_class = scene.target_object.object_class
        limits = ik.planning_limits(robot.arm_limits)
        self.planner = GraspPlanner(load_arm_chain(), limits, seed=scene.seed, obstacles=obstacles)
        self._lifted_at: float | None = None  # when the last lift ended

    def close(self) -> None:
        self.planner.close()

    def run(self, *, first_seen: float | None = None) -> StaticGraspResult:
        """Grasp from where Spot stands; `first_seen` is when the target was first detected,
        if earlier than this (the clock of grasp_time_s starts there)."""
        failure: str | None = None
        planning_time = None
        attempts = 0
        while attempts < self.max_attempts:
            attempts += 1
            self.executor.run_log.log_phase("look")
            estimate, exposed_at = self._look_around()
            if isinstance(estimate, str):
                failure = estimate
                self.executor.run_log.log_failure(failure, final=False)
                break
            first_seen = exposed_at if first_seen is None else first_seen
            self.recorder.log_estimate(
                self.target, position=estimate.position, covariance=estimate.covariance
            )
            self.executor.run_log.log_phase("plan")
            plan = self._plan(estimate)
            planning_time = plan.planning_time_s
            if isinstance(plan, PlanFailure):
                failure = plan.reason
                self.executor.run_log.log_failure(failure, final=False)
                if plan.reason == "unreachable":
                    break
                continue
            self.recorder.log_grasp(plan.candidate.pose, pre_grasp=plan.candidate.pre_grasp)
            self.recorder.log_ee_path(plan.ee_path)
            failure, retry = self._execute(plan, estimate)
            if failure is None:
                return self._result(None, first_seen, attempts, planning_time)
            self.executor.run_log.log_failure(failure, final=False)
            if not retry or failure not in RETRIED:
                break
        return self._result(failure, first_seen, attempts, planning_time)

    def _look_around(self) -> tuple[ObjectEstimate | str, float]:
        """Perceive from where the arm is, then from each LOOK_AROUND pose until the target
        is found; or why not, from the last look. With when the last look's frames were
        exposed."""
        exposed_at = self.robot.time
        estimate = self.perceiver(self.robot, self.target_class)
        for pose in LOOK_AROUND:
            if not isinstance(estimate, str):
                break
            self.executor.move_arm_to(pose)
            exposed_at = self.robot.time
            estimate = self.perceiver(self.robot, self.target_class)
        return estimate, exposed_at

    def _plan(self, estimate: ObjectEstimate) -> GraspPlan | PlanFailure:
        """A grasp plan from where Spot stands, usable after its cost (the arm holding)."""
        plan, seconds = self.executor.compute.run_search(
            self.planner.work,
            lambda: self.planner.plan(
                estimate,
                base=self.robot.base_pose(),
                q_now=self.robot.arm_positions(),
                generator=self.generator,
            ),
        )
        self.executor.think(seconds)
        return plan

    def _result(self, failure, first_seen, attempts, planning_time) -> StaticGraspResult:
        """The run as the strategy reports it (no failure: it claims success), timed to the end
        of its last lift, or to the run's end where it lifted nothing (the judge, who decides
        it, may yet see the object held: tasks/outcome.py `judged`)."""
        ended = self.robot.time if self._lifted_at is None else self._lifted_at
        return StaticGraspResult(
            success=failure is None,
            failure=failure,
            grasp_time_s=None if first_seen is None else ended - first_seen,
            attempts=attempts,
            generator=self.generator,
            planning_time_s=planning_time,
            compute_profile=self.executor.compute.profile,
            compute_scale=self.executor.compute.scale,
            recording=str(self.recorder.path) if self.recorder.path else None,
        )

    # --- execution ------------------------------------------------------------------------
    def _execute(self, plan: GraspPlan, estimate: ObjectEstimate) -> tuple[str | None, bool]:
        """Reach, close, lift and hold: the failure reason (None: it claims success), and
        whether the robot, by its own sensing, sees a reason to try again."""
        robot = self.robot
        self.executor.command("arm", robot.open_gripper)
        self.executor.run_log.log_phase("reach")
        if not self.executor.track(plan.transit):
            self._back_off(plan)
            return "collision", True
        plan = self._refine(plan, estimate)
        if not self.executor.track(plan.approach):
            self._back_off(plan)
            return "collision", True
        self.executor.run_log.log_phase("close")
        self.executor.command("arm", partial(robot.close_gripper, self.grip_force))
        self.executor.wait(CLOSE_TIME, until=FingerWatch(self.robot).stopped)
        self.executor.run_log.log_phase("lift")
        self.executor.track(plan.lift, check_collision=False)
        self._lifted_at = self.robot.time
        self.executor.wait(HOLD_TIME)
        # By its own sensing: fingers that did not close hold something (it claims success, and
        # the world's judge scores the lift); fingers closed on nothing try again.
        if robot.gripper_opening() >= MISSED_OPENING:
            return None, False
        self._back_off(plan)
        return "grasp_missed", True

    def _refine(self, plan: GraspPlan, first: ObjectEstimate) -> GraspPlan:
        """Look again from the pre-grasp, where the wrist camera sees the object from above.

        Spot's body cameras see only the object's front, which biases its centre towards them by
        up to half its depth; from above both sides of the part to grasp are in view (the real
        Spot Arm's gaze step does the same). The views are merged: from this close the camera
        may see only part of the object. A failed look or plan keeps the first plan.
        """
        view = self.perceiver(self.robot, self.target_class)
        if isinstance(view, str):
            return plan
        estimate = first.merged(view)
        self.recorder.log_estimate(
            self.target, position=estimate.position, covariance=estimate.covariance
        )
        start = plan.transit.positions[0]
        refined = self._plan(estimate)
        if isinstance(refined, PlanFailure) or not self.executor.track(refined.transit):
            return plan
        self.recorder.log_grasp(refined.candidate.pose, pre_grasp=refined.candidate.pre_grasp)
        # keep the first transit's start: a retry backs off to where the run began
        return replace(
            refined, transit=ArmTrajectory(np.array([0.0, 1.0]), np.stack([start, start]))
        )

    def _back_off(self, plan: GraspPlan) -> None:
        """Open and return to the start of the transit, so a retry starts from a known pose."""
        self.executor.command("arm", self.robot.open_gripper)
        self.executor.wait(CLOSE_TIME, until=FingerWatch(self.robot).stopped)
        self.executor.move_arm_to(plan.transit.positions[0])


def drive_static_grasp(
    robot: Robot,
    *,
    scene: SceneConfig,
    judge: Judge,
    run_log: RunLog,
    perceiver: Perceiver,
    recorder: Recorder,
    generator: str = "pose_aware",
    max_attempts: int = MAX_ATTEMPTS,
) -> StaticGraspResult:
    """One stationary grasp by any robot standing in `scene`, judged by `judge`."""
    task = StaticGrasp(
        robot,
        perceiver,
        scene=scene,
        recorder=recorder,
        executor=Executor(robot, scene.compute, run_log),
        generator=generator,
        max_attempts=max_attempts,
    )
    run_log.log_setup(cameras=CAMERA_NAMES)
    try:
        result = task.run()
    finally:
        task.close()
    outcome = judged(result, judge, task.executor.step)
    if outcome.failure is not None:
        run_log.log_failure(outcome.failure)
    run_log.log_outcome(outcome.to_json())
    return outcome
