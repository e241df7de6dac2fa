"""Where Spot should stop to grasp.

The report walks along the ray from Spot to the object and stops 1.8 m short, heading
atan2(y, x) + 0.2 rad so that the front-left camera sees the object (FACTS §5). With our arm the
pose-aware grasp reaches the bear best when its centre is ~0.85 m from Spot's centre
(bench/results/stationary_grasp_map.md), so that is the stand-off's default. `reachable_goal`
goes further: it tries stand-offs from that sweet spot outwards and keeps the first from which
the arm can actually do a grasp of this object (IK, straight approach and lift, no collision).
"""

from __future__ import annotations

import math

import numpy as np

from spotgrasp.geometry import SE2, wrap_angle
from spotgrasp.planning.grasp_plan import GraspPlanner
from spotgrasp.planning.grasps import ObjectEstimate
from spotgrasp.sim.base_controller import BaseLimits

STANDOFF = 0.85  # m from Spot's centre to the object: inside the arm's top-down reach (FACTS §5)
REPORT_HEADING_OFFSET = 0.2  # rad: the report's turn so that the front-left camera sees (FACTS §5)
# m: the sweet spot first, then nearer and farther (the stationary map's reachable band)
STANDOFFS = (0.85, 0.78, 0.92, 0.7, 1.0)


def base_goal(
    base: SE2, object_xy: np.ndarray, *, standoff: float = STANDOFF, heading_offset: float = 0.0
) -> SE2:
    """Stop `standoff` short of the object on the ray from Spot, facing it (stepping back if
    Spot is already nearer than that)."""
    dx, dy = float(object_xy[0] - base.x), float(object_xy[1] - base.y)
    distance = math.hypot(dx, dy)
    heading = math.atan2(dy, dx)
    travel = distance - standoff
    return SE2(
        base.x + travel * math.cos(heading),
        base.y + travel * math.sin(heading),
        heading + heading_offset,
    )


def reachable_goal(
    planner: GraspPlanner,
    estimate: ObjectEstimate,
    base: SE2,
    q_ref: np.ndarray,
    *,
    generator: str = "pose_aware",
) -> SE2 | None:
    """The shortest walk on the ray to the object that ends where a grasp is feasible; None if
    no stand-off works (the object is, for example, too close to something)."""
    for standoff in STANDOFFS:
        goal = base_goal(base, estimate.position[:2], standoff=standoff)
        _, feasible = planner.feasible(
            estimate, base=goal, q_now=q_ref, generator=generator, enough=1
        )
        if feasible:
            return goal
    return None


def walk_time(start: SE2, goal: SE2, limits: BaseLimits) -> float:
    """About how long Spot takes from standing to standing (trapezoidal speed profiles), for
    timing an arm motion to arrive with it (the report's requirement 5)."""
    distance = math.hypot(goal.x - start.x, goal.y - start.y)
    turn = abs(wrap_angle(goal.yaw - start.yaw))

    def profile(length: float, speed: float, accel: float) -> float:
        if length <= speed**2 / accel:
            return 2.0 * math.sqrt(length / accel)
        return length / speed + speed / accel

    return max(
        profile(distance, limits.forward, limits.linear_accel),
        profile(turn, limits.turn, limits.angular_accel),
    )
