"""Closed-loop arm control for grasping on the move (as the reactive mobile manipulators of
FACTS §6 do): every control tick the tool's target, held in the odom frame, is re-expressed in
Spot's body frame from odometry, its IK solution is tracked from the last one, and the joints
servo onto it with its motion fed forward. So the arm holds its target while Spot walks, sways
and misses its goal, and nothing has to be re-planned."""

from __future__ import annotations

import numpy as np

from spotgrasp.planning import ik
from spotgrasp.planning.work import Work
from spotgrasp.sim.kinematics import ArmChain

JOINT_GAIN = 4.0  # 1/s: the joints close on their goal at this rate
SPEED_SHARE = 0.7  # of the joint velocity limits (FACTS §1): keeps headroom for tracking
ITERATIONS = 3  # damped least-squares iterations per tick: the target moves little per tick


def solve_near(
    chain: ArmChain,
    q_goal: np.ndarray,
    target_body: np.ndarray,
    limits: ik.Limits,
    work: Work | None = None,
) -> np.ndarray:
    """Track a body-frame tool target (4x4) from the last solution: a few IK iterations keep
    the arm on the branch it started on, so it never swings through itself to follow. The
    iterations are tallied in `work` (a servo tick's are charged per tick instead)."""
    q = np.asarray(q_goal, dtype=float)
    for _ in range(ITERATIONS):
        _, q = ik.dls_step(chain, q, target_body, limits)
    if work is not None:
        work.ik_iterations += ITERATIONS
    return q


def joint_step(
    q: np.ndarray, q_goal: np.ndarray, goal_velocity: np.ndarray, limits: ik.Limits, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """The next joint target and velocity: the goal's own motion fed forward (that is how the
    base's walk enters), plus a proportional pull onto it, within the velocity limits."""
    qd = goal_velocity + JOINT_GAIN * (q_goal - q)
    ratio = np.max(np.abs(qd) / (SPEED_SHARE * limits.velocity))
    if ratio > 1.0:
        qd = qd / ratio
    q_next = np.clip(q + qd * dt, limits.lower, limits.upper)
    return q_next, (q_next - q) / dt


def gaze_target(look_tool: np.ndarray, point_body: np.ndarray) -> np.ndarray:
    """The look pose's tool turned (by the smallest rotation) so that its approach axis, along
    which the wrist camera looks (URDF: the camera shares the tool's z), points at a point."""
    position = look_tool[:3, 3]
    axis = look_tool[:3, 2]
    wanted = point_body - position
    wanted = wanted / np.linalg.norm(wanted)
    turn = np.cross(axis, wanted)
    sin, cos = np.linalg.norm(turn), float(np.dot(axis, wanted))
    target = look_tool.copy()
    if sin > 1e-9:
        k = turn / sin
        kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        rotation = np.eye(3) + sin * kx + (1 - cos) * kx @ kx
        target[:3, :3] = rotation @ look_tool[:3, :3]
    return target


def tool_error(chain: ArmChain, q: np.ndarray, target_body: np.ndarray) -> tuple[float, float]:
    """Position (m) and angle (rad) from the tool to a body-frame target."""
    error = ik.pose_error(target_body, ik.forward(chain, q))
    return float(np.linalg.norm(error[:3])), float(np.linalg.norm(error[3:]))
