"""What the arm can reach from where Spot's body is, and when Spot must stop short: the checks
the continuous strategy (strategies/continuous.py) decides on, as functions of poses and joints.

A grasp is checked from where Spot was to stand when it was chosen; Spot stands where its
tracking error and sway put it, so each check is made again from the body pose now.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from spotgrasp.geometry import SE2, Pose
from spotgrasp.planning import ik, motion, servo
from spotgrasp.planning.base import STANDOFF
from spotgrasp.planning.grasp_plan import REACH, GraspPlanner, body_matrix
from spotgrasp.planning.grasps import GraspCandidate
from spotgrasp.planning.pace import STILL_SPEED
from spotgrasp.planning.work import Work
from spotgrasp.robot import (
    BODY_HALF_LENGTH,
    BODY_HALF_WIDTH,
    DEFAULT_BASE_LIMITS,
    NEAR_DISTANCE,
    ArmChain,
)

REACH_MARGIN = 0.06  # m inside the arm's reach before the pre-grasp is tracked
AT_PRE_GRASP = (0.015, 0.06)  # m, rad: the tool is at the pre-grasp
DESCENT_CHECKS = 6  # points along the way down checked to be within reach from where Spot is
DESCENT_SOLVES = 2  # servo IK solves per point
DESCENT_TOLERANCE = 0.02  # m: the grasp lifts the bear within +-2 cm (grasp_physics.md)
BODY_CLEARANCE = 0.2  # m from Spot's footprint that the object's centre keeps (its radius 0.15)
ESCAPE_DEPTH = 0.01  # m into a padding (2 cm) a planned way may go near its start, going out
ESCAPE_RANGE = 0.1  # rad from the start: near it
PLANNED_GOALS = 3  # joints at the pre-grasp tried: the servo's, then IK's nearest


@dataclass
class Grasp:
    """The chosen grasp in the odom frame."""

    candidate: GraspCandidate
    q_pre: np.ndarray  # the joints at the pre-grasp, from where it was checked
    pre_grasp: Pose
    pose: Pose
    chosen_at: np.ndarray  # the estimate it was chosen for
    chosen_yaw: float  # the axis of the object's top part it was chosen for


def tool_at(chain: ArmChain, q: np.ndarray, body: np.ndarray) -> bool:
    """The tool at joints `q` is at the body-frame pose `body`, within AT_PRE_GRASP."""
    position, angle = servo.tool_error(chain, q, body)
    return position < AT_PRE_GRASP[0] and angle < AT_PRE_GRASP[1]


def pre_grasp_in_reach(planner: GraspPlanner, body_pose: Pose, grasp: Grasp) -> bool:
    """The pre-grasp lies within the arm's reach (less REACH_MARGIN) of its shoulder."""
    body = body_matrix(planner.chain, body_pose, grasp.pre_grasp)
    return bool(np.linalg.norm(body[:3, 3] - planner.shoulder) < REACH - REACH_MARGIN)


def descent_in_reach(
    chain: ArmChain, limits: ik.Limits, body_pose: Pose, q: np.ndarray, grasp: Grasp, work: Work
) -> bool:
    """The arm, at joints `q`, can follow the straight line down to the grasp from `body_pose`:
    it was checked from where Spot was to stop, and a pre-grasp within reach may still leave
    the grasp, lower and farther, a few cm beyond it (the fingers then close on air). Its IK
    iterations are tallied in `work`."""
    for share in np.linspace(0.0, 1.0, DESCENT_CHECKS + 1)[1:]:
        position = grasp.pre_grasp.position + share * (
            grasp.pose.position - grasp.pre_grasp.position
        )
        body = body_matrix(chain, body_pose, Pose(position, grasp.pose.quaternion))
        for _ in range(DESCENT_SOLVES):
            q = servo.solve_near(chain, q, body, limits, work)
    return servo.tool_error(chain, q, body)[0] < DESCENT_TOLERANCE


def must_stop(base: SE2, velocity: np.ndarray, target: np.ndarray, goal: SE2) -> bool:
    """Spot, at `base` walking at `velocity` (odom, m/s), must stop here, braking at its
    limit: it has reached its `goal` with the `target` about to come nearer than the grasp's
    best stand-off (it is overshooting: its tracking error), or, wherever its goal is, the
    target is about to come under its body (its legs would push it away: bench scene 175
    drifted 0.3 m aside and 0.5 m past its goal and pushed the bear 17 cm). A walk that is not
    forwards (a corrective walk back, a turn) is left alone, and so is a goal still beside
    Spot: walking past it is not overshooting."""
    if velocity @ [math.cos(base.yaw), math.sin(base.yaw)] < STILL_SPEED:
        return False  # not walking forwards: a corrective walk back, or turning
    braking = float(velocity @ velocity) / (2.0 * DEFAULT_BASE_LIMITS.linear_accel)
    to_body = base.to_pose(0.0).inverse()
    ahead, aside, _ = to_body.apply(target)
    under = ahead - braking <= BODY_HALF_LENGTH + BODY_CLEARANCE
    if under and abs(aside) <= BODY_HALF_WIDTH + BODY_CLEARANCE:
        return True
    goal_ahead, goal_aside, _ = to_body.apply(np.array([goal.x, goal.y, 0.0]))
    reached = goal_ahead <= braking and abs(goal_aside) <= NEAR_DISTANCE
    return bool(reached and ahead - braking <= STANDOFF)


def planned_way(
    planner: GraspPlanner,
    limits: ik.Limits,
    body_pose: Pose,
    q: np.ndarray,
    q_servo: np.ndarray,
    grasp: Grasp,
) -> np.ndarray | None:
    """A way with OMPL from joints `q` to collision-free joints at the grasp's pre-grasp (the
    servo's goal `q_servo` if it gets there, else IK's nearest few), as the stationary grasp
    plans: its waypoints or None, its work tallied in the planner's. A blocked arm rests on a
    padding's edge, where a contact test comes out either way (pybullet keeps contacts from the last
    test), so near where it is, states up to ESCAPE_DEPTH into a padding count as free: the
    way out."""
    chain = planner.chain
    planner.scene.set_base(body_pose)
    free = planner.scene.collision_fn()
    depth = planner.scene.penetration_fn()
    planner.work.collision_checks += 1
    start_depth = depth(q)
    if start_depth is not None and start_depth > ESCAPE_DEPTH:
        return None

    def free_or_out(x: np.ndarray) -> bool:
        d = depth(x)
        near = float(np.max(np.abs(x - q))) < ESCAPE_RANGE
        return d is None or (near and d <= ESCAPE_DEPTH)

    body = body_matrix(chain, body_pose, grasp.pre_grasp)
    solved = ik.solve(
        chain,
        body,
        limits=limits,
        is_valid=free,
        seeds=[grasp.q_pre],
        rng=planner.rng,
        reference=q,
        work=planner.work,
    )
    # where the servo was pulling, unless its solver stalled short of the pre-grasp: a way
    # there, where the arm already stood, changed nothing (bench scenes 52 and 73)
    goals = (
        [q_servo] if tool_at(chain, q_servo, body) and planner.work.counted(free)(q_servo) else []
    )
    for goal in [*goals, *solved][:PLANNED_GOALS]:
        path = motion.plan(
            q, goal, free_or_out, limits, seed=planner.ompl_seed(), work=planner.work
        )
        if path is not None:
            return path.waypoints
    return None
