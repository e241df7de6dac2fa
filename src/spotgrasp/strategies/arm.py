"""The continuous strategy's arm: one servo tick at a time towards a tool target in the odom
frame (or gazing at the object), and the grasp's straight moves and holds built on it.

The servo tracks its IK from the last solution each tick (planning/servo.py), from where Spot's
body is (odometry's 6-DoF pose), so the arm absorbs the gait's sway and Spot's tracking error.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from functools import partial

import numpy as np

from spotgrasp.geometry import SE2, Pose
from spotgrasp.planning import ik, servo
from spotgrasp.planning.grasp_plan import body_matrix
from spotgrasp.planning.pace import ARRIVED, SETTLE_MAX
from spotgrasp.robot import LOOK_POSE
from spotgrasp.strategies.session import Session


class ArmServo:
    """The arm's closed loop, one tick every `every` physics steps. Its mode is "gaze" (no
    target) or "grasp"; a new grasp (`aim`) starts its IK from the joints the grasp was checked
    on, so the servo stays on that branch."""

    def __init__(self, session: Session, every: int):
        self.session = session
        self.robot = session.robot
        self.every = every
        self.look_tool = ik.forward(session.chain, np.asarray(LOOK_POSE))
        self.mode = "gaze"
        self.q_goal = self.robot.arm_positions()  # the IK solution tracked from tick to tick
        self.branch = self.q_goal  # where a new grasp's IK starts from

    def aim(self, q_pre: np.ndarray) -> None:
        """A new grasp, checked on joints `q_pre` at its pre-grasp: the next tick towards a
        target starts from them."""
        self.branch = q_pre
        self.mode = "new grasp"

    def tick(
        self, target: Pose | None, *, seen_from: SE2 | None = None, touching: bool = False
    ) -> None:
        """One servo tick every `every` steps: towards `target` (odom) as seen from where Spot's
        body is (or from the stance `seen_from`), or gazing at the object when None. A state the
        planning scene finds in collision is not commanded, unless the arm is already in that
        collision and the step goes no deeper (out of it)."""
        robot, session = self.robot, self.session
        if robot.steps % self.every:
            return
        started = time.perf_counter()
        body_pose = robot.body_pose()
        chain = session.chain
        mode = "gaze" if target is None else "grasp"
        if mode != self.mode:
            self.mode = mode
            self.q_goal = robot.arm_positions() if target is None else self.branch
        if target is None:
            point = body_pose.inverse().apply(session.track.position)
            body = servo.gaze_target(self.look_tool, point)
        else:
            body = body_matrix(chain, seen_from or body_pose, target)
        dt = self.every * robot.timestep
        q_goal = servo.solve_near(chain, self.q_goal, body, session.limits)
        goal_velocity, self.q_goal = (q_goal - self.q_goal) / dt, q_goal
        q = robot.arm_positions()
        q_next, qd = servo.joint_step(q, q_goal, goal_velocity, session.limits, dt)
        scene = session.planner.scene
        scene.set_base(body_pose)
        depth = scene.penetration_fn(touch_object=touching)
        blocked = depth(q_next)
        if blocked is not None and ((now := depth(q)) is None or blocked > now):
            q_next, qd = q, np.zeros_like(q)
        compute = session.executor.compute
        after = compute.cost("servo_ik", wall=time.perf_counter() - started)
        session.executor.send("arm", partial(robot.servo_arm, q_next, qd), after=after)

    def move_tool(self, start: Pose, end: Pose, speed: float) -> None:
        """Slide the odom-frame target along a straight line at `speed`, servoing, until the
        tool is there (or SETTLE_MAX after the target got there)."""
        duration = max(float(np.linalg.norm(end.position - start.position)) / speed, 0.1)
        self.session.recorder.log_ee_path(np.array([start.position, end.position]))
        began = self.robot.time
        while self.robot.time - began < duration + SETTLE_MAX:
            share = min((self.robot.time - began) / duration, 1.0)
            target = Pose(start.position + share * (end.position - start.position), end.quaternion)
            self.tick(target, touching=True)
            self.session.executor.step()
            if share >= 1.0 and self.tool_error(end) < ARRIVED:
                break

    def hold_at(
        self, target: Pose, seconds: float, until: Callable[[], bool] = lambda: False
    ) -> None:
        """Servo at `target` for `seconds`, or until `until()`."""
        end = self.robot.time + seconds
        while self.robot.time < end and not until():
            self.tick(target, touching=True)
            self.session.executor.step()

    def tool_error(self, target: Pose) -> float:
        """How far the tool is from `target` (odom), m."""
        chain = self.session.chain
        body = body_matrix(chain, self.robot.body_pose(), target)
        return servo.tool_error(chain, self.robot.arm_positions(), body)[0]
