"""Where Spot should stop to grasp.

The report walks along the ray from Spot to the object and stops 1.8 m short, heading
atan2(y, x) + 0.2 rad so that the front-left camera sees the object (FACTS §5). With our arm the
pose-aware grasp reaches the bear best when its centre is ~0.85 m from Spot's centre
(bench/results/stationary_grasp_map.md), so that is the stand-off's default. `reachable_goal`
goes further: it tries stand-offs from that sweet spot outwards and keeps the first from which
the arm can actually do a grasp of this object (IK, straight approach and lift, no collision).
Every goal keeps Spot's footprint clear of the other objects perceived (by Spot's avoidance
padding, sim/avoidance.py); where one blocks the straight approach, the approach turns about the
object (BEARINGS) to where none does.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence

import numpy as np

from spotgrasp.geometry import SE2, wrap_angle
from spotgrasp.planning.grasp_plan import GraspPlanner
from spotgrasp.planning.grasps import ObjectEstimate
from spotgrasp.sim.avoidance import Keepout, footprint_clear
from spotgrasp.sim.base_controller import BaseLimits

STANDOFF = 0.85  # m from Spot's centre to the object: inside the arm's top-down reach (FACTS §5)
REPORT_HEADING_OFFSET = 0.2  # rad: the report's turn so that the front-left camera sees (FACTS §5)
# m: the sweet spot first, then nearer and farther (the stationary map's reachable band)
STANDOFFS = (0.85, 0.78, 0.92, 0.7, 1.0)
# rad about the object from the straight approach, tried in turn only where another object
# stands on a straight goal's footprint: 20 deg steps, nearest first, up to 60 deg either way
# (a choice).
BEARINGS = (0.0, 0.35, -0.35, 0.7, -0.7, 1.05, -1.05)


def base_goal(
    base: SE2,
    object_xy: np.ndarray,
    *,
    standoff: float = STANDOFF,
    heading_offset: float = 0.0,
    bearing: float = 0.0,
) -> SE2:
    """Stop `standoff` short of the object on the ray from Spot, facing it (stepping back if
    Spot is already nearer than that); with a `bearing`, on that ray turned about the object."""
    dx, dy = float(object_xy[0] - base.x), float(object_xy[1] - base.y)
    heading = math.atan2(dy, dx) + bearing
    x = float(object_xy[0]) - standoff * math.cos(heading)
    y = float(object_xy[1]) - standoff * math.sin(heading)
    return SE2(x, y, heading + heading_offset)


def clear_goals(
    base: SE2,
    object_xy: np.ndarray,
    keepouts: Sequence[Keepout],
    *,
    standoffs: Sequence[float] = STANDOFFS,
    heading_offset: float = 0.0,
) -> Iterator[SE2]:
    """The goals at each stand-off on the straight ray whose footprint is clear of every
    keep-out; only where one is not, then those on the turned rays (BEARINGS)."""
    blocked = False
    for bearing in BEARINGS:
        if bearing and not blocked:
            return
        for standoff in standoffs:
            goal = base_goal(
                base, object_xy, standoff=standoff, heading_offset=heading_offset, bearing=bearing
            )
            if footprint_clear(goal, keepouts):
                yield goal
            else:
                blocked = True


def clear_goal(
    base: SE2,
    object_xy: np.ndarray,
    keepouts: Sequence[Keepout],
    *,
    standoff: float = STANDOFF,
    heading_offset: float = 0.0,
) -> SE2:
    """The proximity rule's goal (`base_goal`), turned about the object where another object
    stands on its footprint; the straight one where every turn is blocked too."""
    straight = base_goal(base, object_xy, standoff=standoff, heading_offset=heading_offset)
    goals = clear_goals(
        base, object_xy, keepouts, standoffs=(standoff,), heading_offset=heading_offset
    )
    return next(goals, straight)


def reachable_goal(
    planner: GraspPlanner,
    estimate: ObjectEstimate,
    base: SE2,
    q_ref: np.ndarray,
    *,
    generator: str = "pose_aware",
) -> SE2 | None:
    """The shortest walk on the ray to the object that ends where a grasp is feasible and Spot's
    footprint is clear of the other objects perceived; None if no stand-off works (the object
    is, for example, too close to something)."""
    for goal in clear_goals(base, estimate.position[:2], perceived_keepouts(planner, estimate)):
        _, feasible = planner.feasible(
            estimate, base=goal, q_now=q_ref, generator=generator, enough=1
        )
        if feasible:
            return goal
    return None


def perceived_keepouts(planner: GraspPlanner, estimate: ObjectEstimate) -> list[Keepout]:
    """The objects the planner knows of besides the estimated target, as Spot's avoidance
    holds them."""
    obstacles = planner.obstacles
    return [] if obstacles is None else obstacles.keepouts(target=estimate.position)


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
