"""The continuous strategy: grasp on the move, closed loop at the camera rate.

While Spot walks, the arm keeps the wrist camera on the object; every camera period the fused
estimate takes in the new views (the front cameras too, once near), and the base goal and the
grasp are corrected when it moves or its top part turns. When Spot is as far from its goal as
the arm is from the pre-grasp (in time), the arm starts reaching for it as seen from the goal;
once the pre-grasp is within reach the arm tracks it in the odom frame (planning/servo.py), so
Spot's tracking error and sway are absorbed by the arm instead of being planned around. Once
Spot has slowed and the tool is at the pre-grasp (and the way down is within reach from where
Spot is), Spot is told to stop, and the tool goes straight down, closes until the fingers stop,
and lifts: one motion, no re-plan.
Spot is also stopped, wherever its goal is, before the object would come under its body.
Compute costs time (tasks/compute.py): a look's frames are exposed now and fused when their
result is due (one look in flight: the detector runs one at a time), a grasp choice, a base goal
or a planned way is adopted after its cost, and servo and base commands arrive after theirs;
meanwhile the loop goes on (Spot walking, the arm servoing, looks fused) but decides nothing.
If Spot stands still and the arm gets no nearer the pre-grasp, the way there is planned with
OMPL; if Spot stands with the grasp out of reach (a large tracking error), it is sent a short
corrective walk, on which the arm gazes; a missed grasp opens, rises back to the pre-grasp and
tries again. What the arm reaches from where Spot stands, and when Spot must stop short, are
checked by strategies/reach.py; the arm's servo is strategies/arm.py.

Over 400 lines for a reason: one state machine, whose choices (Spot's goal, the grasp, a planned
way, a corrective walk, another attempt) all read and change the same state; what it drives and
checks is already apart (arm.py, reach.py, session.py).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import TypeVar

import numpy as np

from spotgrasp.geometry import SE2, Pose, wrap_angle
from spotgrasp.planning import motion, servo
from spotgrasp.planning.base import (
    base_goal,
    clear_goal,
    perceived_keepouts,
    reachable_goal,
    walk_time,
)
from spotgrasp.planning.grasp_plan import LIFT, body_matrix
from spotgrasp.planning.grasps import ObjectEstimate, top_part_yaw
from spotgrasp.planning.pace import DESCEND_SPEED, LIFT_SPEED
from spotgrasp.robot import DEFAULT_BASE_LIMITS, BaseStatus
from spotgrasp.strategies.arm import ArmServo
from spotgrasp.strategies.reach import (
    Grasp,
    descent_in_reach,
    must_stop,
    planned_way,
    pre_grasp_in_reach,
    tool_at,
)
from spotgrasp.strategies.session import DynamicGraspResult, Session, standing_still
from spotgrasp.tasks.execution import FingerWatch
from spotgrasp.tasks.perceive import DetectingPerceiver, Look
from spotgrasp.tasks.static_grasp import CLOSE_TIME, GRIP_FORCE, HOLD_TIME, MISSED_OPENING

log = logging.getLogger(__name__)
Result = TypeVar("Result")


@dataclass(frozen=True)
class ContinuousPreset:
    """The continuous strategy's tuning."""

    servo_every: int = 4  # physics steps per servo tick: 60 Hz at 240 Hz physics
    front_range: float = 2.0  # m from Spot's centre: nearer, the front cameras join the wrist's
    arm_settle: float = 0.5  # s the servo's pull takes to close the last few cm, beyond travel
    slow_base: float = 0.25  # m/s: slow enough to go down (the servo absorbs the rest of the stop)
    replan_move: float = 0.03  # m the estimate moves before the grasp is chosen again
    replan_turn: float = math.radians(30.0)  # or its top part's axis turns
    regrasp_move: float = 0.02  # m Spot moves before an out-of-reach descent chooses again
    refresh_move: float = 0.01  # m the estimate moved since the grasp was chosen: chosen again
    regoal_move: float = 0.06  # m it moves before Spot's goal is corrected while walking
    stuck_time: float = 1.0  # s standing, the arm no nearer its pre-grasp, before acting
    progress: float = 0.01  # m (or 0.1 rad): the arm got this much nearer its pre-grasp
    max_corrections: int = 2  # corrective walks
    max_attempts: int = 3  # grasps (closings) before giving up
    missed_again: float = 0.02  # m: a candidate this near a grasp that closed on nothing
    pushed: float = 0.05  # m (1 sigma): how far a missed grasp may have pushed the object
    timeout: float = 45.0  # s of simulated time after the first detection
    # m from the object: where Spot walks to look again when no goal was clear from afar (its
    # front cameras see from 2 m: front_range; a ring 0.8 m about the object stays ahead of its
    # nose)
    nearer_look: float = 1.5


CONTINUOUS = ContinuousPreset()


class ContinuousGrasp:
    """One closed-loop grasp on the move; `run()` returns the result."""

    def __init__(self, session: Session, preset: ContinuousPreset = CONTINUOUS):
        self.session = session
        self.preset = preset
        self.robot = session.robot
        self.executor = session.executor
        self.compute = session.executor.compute
        self.track = session.track
        self.arm = ArmServo(session, preset.servo_every)
        rate = session.scene.cameras.wrist or 5.0
        self.look_period = 1.0 / rate
        self.grasp: Grasp | None = None
        self.missed: list[np.ndarray] = []  # where grasps closed on nothing
        self.corrections = 0
        self.correcting = False  # on a corrective walk: the arm gazes until Spot stands
        self.attempts = 0
        self.nearest = math.inf  # the tool's closest approach to the grasp's pre-grasp so far
        self.regrasped_at: SE2 | None = None  # where the grasp was last chosen for a descent
        self.planned_for: Grasp | None = None  # the grasp whose way the planner was asked for
        self.turn_seen: float | None = None  # the top part's axis if the last look saw it turned
        self.next_look = math.inf  # when the next look may be exposed (the loop sets it)
        self.in_flight: Look | None = None  # a look exposed, its result not yet due

    # --- the loop -----------------------------------------------------------------------
    def run(self) -> DynamicGraspResult:
        session = self.session
        estimate = session.first_look()
        if not self.track.initialised:
            return session.finish(estimate)
        if isinstance(estimate, str):  # beyond the depth range: walk at it, look on the way
            goal = base_goal(self.robot.base_pose(), self.track.position[:2])
        else:
            goal = self._reachable_goal(estimate)
            if goal is None:  # nowhere clear of the others as seen from afar: look from nearer
                goal = self._nearer_look_goal(estimate)
            elif not self._choose_grasp(estimate, goal):
                return session.finish("unreachable")
        self._send(goal)
        session.clock.enter("walk_and_reach")
        return self._loop()

    def _send(self, goal: SE2) -> None:
        self.session.goal = goal
        self.session.recorder.log_base_goal(goal.to_pose(0.0))
        self.executor.send("spot", partial(self.robot.command_base_goal, goal))

    def _stop(self) -> None:
        self.executor.send("spot", self.robot.stop_base)

    def _loop(self) -> DynamicGraspResult:
        session = self.session
        deadline = session.first_seen + self.preset.timeout
        self.next_look = self.robot.time + self.look_period
        stuck_since: float | None = None
        blocked_since: float | None = None  # at the pre-grasp, the way down out of reach
        while self.robot.time < deadline:
            reachable = self._tick()
            if reachable and self._ready_to_descend():
                stuck_since = None
                if not self._descent_reachable():  # give Spot time to settle, then act
                    blocked_since = blocked_since or self.robot.time
                    if self.robot.time - blocked_since > self.preset.stuck_time:
                        blocked_since = None
                        failure = self._regrasp_from_here()
                        if failure is not None:
                            return session.finish(failure, attempts=max(self.attempts, 1))
                    continue
                blocked_since = None
                if self._refresh_grasp():
                    continue
                outcome = self._grasp()
                if outcome is not None:
                    return outcome
                if self.attempts >= self.preset.max_attempts:
                    return session.finish("grasp_missed", attempts=self.attempts)
                continue
            # Spot standing still counts as stuck even with its goal not reached: its obstacle
            # avoidance can hold it short between two objects, "near" its goal for good
            # (configs/clutter.yaml timed out so)
            moving = self.executor.in_flight("spot") or not standing_still(self.robot)
            if moving or (reachable and self._approaching()):
                stuck_since = None
                continue
            stuck_since = stuck_since or self.robot.time
            if self.robot.time - stuck_since > self.preset.stuck_time:
                stuck_since = None
                if reachable and self._plan_the_way():
                    continue
                failure = self._correct_base()
                if failure is not None:
                    return session.finish(failure, attempts=max(self.attempts, 1))
        return session.finish("timeout", attempts=max(self.attempts, 1))

    def _tick(self, *, decide: bool = True) -> bool:
        """One physics step of the loop: looks exposed and fused (and, if `decide`, acted on),
        the arm servoed, Spot stopped where it must; whether the pre-grasp is within reach."""
        self._perceive(decide=decide)
        self.correcting = self.correcting and self._walking()
        reachable = not self.correcting and self._pre_grasp_reachable()
        if reachable:
            self.arm.tick(self.grasp.pre_grasp)
        elif not self.correcting and self._time_to_reach():
            self.arm.tick(self.grasp.pre_grasp, seen_from=self.session.goal)
        else:
            self.arm.tick(None)
        self.executor.step()
        if self._must_stop():
            self._stop()
        return reachable

    def _search(self, search: Callable[[], Result]) -> Result:
        """Spot CORE runs a search over the planner: the loop goes on for the cost of the work
        it did, deciding nothing new, before the caller adopts its result."""
        result, seconds = self.compute.run_search(self.session.planner.work, search)
        self._busy(seconds)
        return result

    def _busy(self, seconds: float) -> None:
        end = self.robot.time + seconds
        while self.robot.time < end:
            self._tick(decide=False)

    def _walking(self) -> bool:
        """Spot is on its way to a goal (not at it, not under a velocity command), or a command
        to it is on its way."""
        return self.executor.in_flight("spot") or self.robot.base_status() not in (
            BaseStatus.AT,
            BaseStatus.IDLE,
        )

    def _approaching(self) -> bool:
        """The arm is still closing on the pre-grasp: Spot standing is not yet stuck (a grasp
        chosen as Spot stops may need a large arm motion)."""
        body = body_matrix(self.session.chain, self.robot.body_pose(), self.grasp.pre_grasp)
        position, angle = servo.tool_error(self.session.chain, self.robot.arm_positions(), body)
        error = position + 0.1 * angle
        if error < self.nearest - self.preset.progress:
            self.nearest = error
            return True
        return False

    def _must_stop(self) -> bool:
        """Spot must stop here (strategies/reach.py's `must_stop`); not while a command to it is on
        its way, nor when it is not walking to a goal."""
        if self.executor.in_flight("spot") or not self._walking():
            return False
        return must_stop(
            self.robot.base_pose(),
            self.robot.base_velocity_odom()[:2],
            self.track.position,
            self.session.goal,
        )

    # --- perception and choices -----------------------------------------------------------
    def _perceive(self, *, decide: bool) -> None:
        """Every camera period, with no look in flight, expose the wrist camera (and the front
        ones once near); fuse a look once its result is due, and act on it if `decide`. Looks
        missed during a grasp are not caught up."""
        if self.in_flight is None and self.robot.time >= self.next_look:
            self.next_look = self.robot.time + self.look_period
            cameras = ("wrist", "spot_left", "spot_right") if self._near() else ("wrist",)
            self.in_flight = self.session.perceiver(cameras).expose(self.robot, self.track)
        look = self.in_flight
        if look is not None and self.robot.time >= look.ready_at:
            self.in_flight = None
            self._look(look, decide=decide)

    def _look(self, look: Look, *, decide: bool) -> None:
        """A look's result: fused, then corrections follow (if `decide`).
        Spot's goal moves only when the estimate moved and the grasp no longer works from it:
        re-choosing the goal from every new estimate made Spot hunt between near-equal goals
        and never settle. The top part seen turned re-chooses the grasp only: the front
        cameras, near, see the part to grasp better than the wrist did from afar."""
        seen = DetectingPerceiver.fuse(look, self.track)
        estimate = DetectingPerceiver.estimate(self.track, seen=seen)
        if isinstance(estimate, str):
            return
        self.session.recorder.log_estimate(
            self.session.scene.target, position=estimate.position, covariance=estimate.covariance
        )
        if not decide:
            return
        moved = self.grasp is None or (
            np.linalg.norm(estimate.position - self.grasp.chosen_at) >= self.preset.replan_move
        )
        if not moved and not self._turned(estimate):
            return
        walking = self._walking()
        if self._choose_grasp(estimate, self.session.goal if walking else self.robot.base_pose()):
            return
        if walking and moved:  # the grasp no longer works from Spot's goal: move the goal
            goal = self._reachable_goal(estimate)
            old = self.session.goal
            if (
                goal is not None
                and np.hypot(goal.x - old.x, goal.y - old.y) > self.preset.regoal_move
            ):
                self._send(goal)
                self._choose_grasp(estimate, goal)

    def _turned(self, estimate: ObjectEstimate) -> bool:
        """The object's top part is seen turned from the grasp's at two looks in a row that
        agree on its new axis. One look is not enough: a bear's head can read as two axes 51 deg
        apart at alternate looks, and re-choosing the grasp at each kept the arm from ever
        reaching it (bench scene 170)."""
        yaw = top_part_yaw(estimate)
        previous, self.turn_seen = self.turn_seen, None
        if _axis_turn(yaw, self.grasp.chosen_yaw) < self.preset.replan_turn:
            return False
        self.turn_seen = yaw
        return previous is not None and _axis_turn(yaw, previous) < self.preset.replan_turn

    def _reachable_goal(self, estimate: ObjectEstimate) -> SE2 | None:
        """Where Spot can grasp from (planning/base.py), after its cost."""
        return self._search(
            lambda: reachable_goal(
                self.session.planner, estimate, self.robot.base_pose(), self.robot.arm_positions()
            )
        )

    def _nearer_look_goal(self, estimate: ObjectEstimate) -> SE2:
        """Where to walk when no goal is clear of the other objects as seen from afar: short of
        them, on the straight ray. Seen from 3.5 m a duck or a mug 0.65 m from the bear is held
        as a circle of 0.2-0.3 m radius (its position's uncertainty) and a ring of them left no
        goal (configs/clutter.yaml); on the way the looks sharpen them and `_look` moves the
        goal to one that is clear, or, once Spot stands, the walk is corrected."""
        keepouts = perceived_keepouts(self.session.planner, estimate)
        log.info("continuous: no goal clear of the others from here; looking from nearer")
        return clear_goal(
            self.robot.base_pose(),
            estimate.position[:2],
            keepouts,
            standoff=self.preset.nearer_look,
        )

    def _choose_grasp(self, estimate: ObjectEstimate, base: SE2) -> bool:
        """The grasp as seen from `base` (where Spot will stand), least arm motion first,
        adopted after its cost; whether there is one (if not, the last one is kept)."""
        _, feasible = self._search(
            lambda: self.session.planner.feasible(
                estimate,
                base=base,
                q_now=self.robot.arm_positions(),
                generator=self.session.generator,
            )
        )
        if not feasible:
            return False
        untried = [
            f
            for f in feasible
            if all(
                np.linalg.norm(f[0].pose.position - p) > self.preset.missed_again
                for p in self.missed
            )
        ]
        candidate, approach, _ = (untried or feasible)[0]
        self.grasp = Grasp(
            candidate,
            approach[0],
            candidate.pre_grasp,
            candidate.pose,
            estimate.position,
            top_part_yaw(estimate),
        )
        self.arm.aim(self.grasp.q_pre)
        self.nearest = math.inf
        self.turn_seen = None
        self.session.recorder.log_grasp(candidate.pose, pre_grasp=candidate.pre_grasp)
        return True

    def _near(self) -> bool:
        """Near enough for the front cameras to see the object."""
        base = self.robot.base_pose()
        return bool(
            np.hypot(*(self.track.position[:2] - [base.x, base.y])) < self.preset.front_range
        )

    def _time_to_reach(self) -> bool:
        """Spot will be at its goal before the arm, gazing, could get from here to the
        pre-grasp: start reaching for it as it will be seen from the goal (the wrist camera
        then looks down; the front cameras take over once near)."""
        if self.grasp is None or not self._walking():
            return False
        if self.arm.mode == "grasp":  # already reaching: the shrinking travel must not stop it
            return True
        limits = self.session.limits
        travel = np.abs(self.grasp.q_pre - self.robot.arm_positions())
        arm_time = (
            float(np.max(travel / (servo.SPEED_SHARE * limits.velocity))) + self.preset.arm_settle
        )
        walk = walk_time(self.robot.base_pose(), self.session.goal, DEFAULT_BASE_LIMITS)
        return walk <= arm_time

    def _pre_grasp_reachable(self) -> bool:
        return self.grasp is not None and pre_grasp_in_reach(
            self.session.planner, self.robot.body_pose(), self.grasp
        )

    def _ready_to_descend(self) -> bool:
        speed = np.linalg.norm(self.robot.base_velocity_odom()[:2])
        body = body_matrix(self.session.chain, self.robot.body_pose(), self.grasp.pre_grasp)
        return speed < self.preset.slow_base and tool_at(
            self.session.chain, self.robot.arm_positions(), body
        )

    def _descent_reachable(self) -> bool:
        """Whether the way down is within reach from here, after the check's cost."""
        return self._search(
            lambda: descent_in_reach(
                self.session.chain,
                self.session.limits,
                self.robot.body_pose(),
                self.robot.arm_positions(),
                self.grasp,
                self.session.planner.work,
            )
        )

    def _refresh_grasp(self) -> bool:
        """At the pre-grasp, about to go down: a grasp chosen for an estimate that has since
        moved by more than `refresh_move` is chosen again, from here, for the estimate now. It
        holds the bear within +-2 cm, and one chosen from afar (the first look, 3-5 m away) may
        be 2 cm off where the nearer looks put the bear: bench scene 6 missed three times so,
        pushing the bear further each time. Whether it was chosen again."""
        estimate = DetectingPerceiver.estimate(self.track, seen=True)
        if isinstance(estimate, str):
            return False
        if np.linalg.norm(estimate.position - self.grasp.chosen_at) <= self.preset.refresh_move:
            return False
        return self._choose_grasp(estimate, self.robot.base_pose())

    def _regrasp_from_here(self) -> str | None:
        """The way down is out of reach from where Spot is: choose the grasp again as seen
        from here (a tilted one reaches farther); if that was done here already, or none
        works from here, a corrective walk. Why not, if neither."""
        base = self.robot.base_pose()
        done_here = self.regrasped_at is not None and (
            np.hypot(base.x - self.regrasped_at.x, base.y - self.regrasped_at.y)
            < self.preset.regrasp_move
        )
        estimate = DetectingPerceiver.estimate(self.track, seen=True)
        if isinstance(estimate, str):
            return estimate
        self.regrasped_at = base
        if not done_here and self._choose_grasp(estimate, base):
            return None
        return self._correct_base()

    def _plan_the_way(self) -> bool:
        """The servo's straight pull in joint space towards the pre-grasp is blocked (the way
        passes through Spot's body, the arm itself or the object), or its solver stalled short
        of it: plan the way round (strategies/reach.py's `planned_way`) and follow it, after its
        cost. Once per grasp; whether the arm got there."""
        if self.planned_for is self.grasp:
            return False
        self.planned_for = self.grasp
        way = self._search(
            lambda: planned_way(
                self.session.planner,
                self.session.limits,
                self.robot.body_pose(),
                self.robot.arm_positions(),
                self.arm.q_goal,
                self.grasp,
            )
        )
        if way is None:
            return False
        log.info("continuous: the servo is blocked; following a planned way")
        self.arm.q_goal = way[-1]
        return self.executor.track(motion.time_parametrise(way, self.session.limits))

    def _correct_base(self) -> str | None:
        """Spot stopped where it cannot grasp: a short walk from here; or why not. The arm
        gazes on the way, then reaches from where Spot stands: one left reaching, stalled on
        the floor's padding (bench scene 49) or on another branch (138), was carried into the
        object by the walk, pushing it, and the wrist camera, inside it, saw no depth."""
        self.corrections += 1
        estimate = DetectingPerceiver.estimate(self.track, seen=True)
        if isinstance(estimate, str):
            return estimate
        if self.corrections > self.preset.max_corrections:
            return "unreachable"
        goal = self._reachable_goal(estimate)
        if goal is None:
            return "unreachable"
        log.info("continuous: grasp out of reach where Spot stopped; corrective walk")
        self._send(goal)
        self.correcting = True
        self._choose_grasp(estimate, goal)
        return None

    # --- the grasp ------------------------------------------------------------------------
    def _grasp(self) -> DynamicGraspResult | None:
        """Stop Spot, go down, close, lift, hold. The result, or None to try again."""
        session, robot = self.session, self.robot
        self.attempts += 1
        session.clock.enter("grasp")
        self._stop()
        grasp = self.grasp
        self.executor.send("arm", robot.open_gripper)
        self.arm.move_tool(grasp.pre_grasp, grasp.pose, DESCEND_SPEED)
        self.executor.send("arm", partial(robot.close_gripper, GRIP_FORCE))
        self.arm.hold_at(grasp.pose, CLOSE_TIME, until=FingerWatch(self.robot).stopped)
        session.clock.enter("lift")
        lifted = Pose(grasp.pose.position + np.array([0.0, 0.0, LIFT]), grasp.pose.quaternion)
        self.arm.move_tool(grasp.pose, lifted, LIFT_SPEED)
        grasp_time = self.robot.time - session.first_seen
        self.arm.hold_at(lifted, HOLD_TIME)
        if robot.gripper_opening() >= MISSED_OPENING:  # holding something: the judge scores it
            return session.finish(None, grasp_time=grasp_time, attempts=self.attempts)
        self.executor.send("arm", robot.open_gripper)
        self.arm.hold_at(lifted, CLOSE_TIME, until=FingerWatch(self.robot).stopped)
        self.missed.append(grasp.pose.position)
        self.track.disturb(self.preset.pushed)
        self.grasp = None  # the next look chooses again, from where the object is now
        session.clock.enter("walk_and_reach")
        return None


def _axis_turn(a: float, b: float) -> float:
    """The angle between two horizontal axes, in [0, pi/2] (the gripper is symmetric)."""
    return abs(wrap_angle(2.0 * (a - b))) / 2


def run_continuous(session: Session, preset: ContinuousPreset = CONTINUOUS) -> DynamicGraspResult:
    return ContinuousGrasp(session, preset).run()
