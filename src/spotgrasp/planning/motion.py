"""Joint-space motion planning with OMPL 2, behind `plan()`; OMPL types never leave this module.

`plan(start, goal, is_valid, limits, seed=...)` returns a collision-free `JointPath` or None.
The planner is chosen by name from `PLANNERS` (RRTConnect by default, as the report's MoveIt
used). A search is seeded and bounded by the states it checks, not by wall time, so that one
seed gives one path on any machine load; the states it checked are what it costs the robot
(tasks/compute.py).
Edges are checked every `RESOLUTION` rad, the path is simplified by OMPL's shortcutting, and
`time_parametrise` turns it into a timed trajectory within the velocity and acceleration limits.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from spotgrasp.planning.ik import Limits, StateValidity
from spotgrasp.planning.work import Work
from spotgrasp.sim.robot import ArmTrajectory

# Edge checking step (rad of the largest joint motion): at the arm's 0.9 m reach (FACTS §1) it
# moves the tool <= 1.8 cm between checks, under the planning scene's 2 cm clearances. (OMPL's
# default, 1% of the space's extent, is ~0.27 rad here: FACTS §4.) A planned path is checked
# again at FINE_RESOLUTION before it is returned, as tests/test_motion.py checks it.
RESOLUTION = 0.02
FINE_RESOLUTION = RESOLUTION / 10  # the planned path's final check
# States a search may check, simplification included: at 40-80 us a check (FACTS §4) about the
# 1 s that searches had when they were bounded by wall time.
MAX_CHECKS = 15_000
SIMPLIFY_FRACTION = 0.5  # share of the checks left after solving that shortcutting may use
SAMPLE_DT = 0.02  # s between trajectory samples (50 Hz, the sim's arm controller interpolates)

log = logging.getLogger(__name__)

PLANNERS: dict[str, Callable[[ob.SpaceInformation], ob.Planner]] = {
    "RRTConnect": og.RRTConnect,
    "RRT": og.RRT,
    "PRM": og.PRM,
    "KPIECE1": og.KPIECE1,
    "BKPIECE1": og.BKPIECE1,
    "LBKPIECE1": og.LBKPIECE1,
    "RRTstar": og.RRTstar,
    "BITstar": og.BITstar,
    "AORRTC": og.AORRTC,
}


@dataclass(frozen=True)
class JointPath:
    """Waypoints (N x 7) joined by straight joint-space segments, each checked collision-free."""

    waypoints: np.ndarray
    planning_time_s: float  # wall time
    planner: str
    checks: int  # states checked, the end states' included


def _state(si: ob.SpaceInformation, q: np.ndarray) -> ob.State:
    state = si.allocState()
    state[0 : len(q)] = [float(v) for v in q]  # OMPL 2: no ScopedState (FACTS §4)
    return state


class _Counted:
    """A validity function that counts its calls: the search's budget and its cost."""

    def __init__(self, is_valid: StateValidity):
        self.is_valid = is_valid
        self.calls = 0

    def __call__(self, q: np.ndarray) -> bool:
        self.calls += 1
        return self.is_valid(q)

    def until(self, calls: int) -> ob.PlannerTerminationCondition:
        """OMPL's stop condition: `calls` states checked (deterministic, unlike a timeout)."""
        return ob.PlannerTerminationCondition(lambda: self.calls >= calls)


def _seed_ompl(seed: int) -> None:
    """Seed OMPL's random numbers. OMPL 2.0.1 reseeds even after its first draw, but logs an
    error saying it may not (checked: two searches with one seed give one path)."""
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(seed)
    ou.setLogLevel(ou.LOG_WARN)


def plan(
    start: np.ndarray,
    goal: np.ndarray,
    is_valid: StateValidity,
    limits: Limits,
    *,
    seed: int,
    max_checks: int = MAX_CHECKS,
    planner: str = "RRTConnect",
    work: Work | None = None,
) -> JointPath | None:
    """A collision-free joint path from start to goal, or None (invalid ends, or no path within
    `max_checks` checked states). `seed` (>= 1) fixes OMPL's random numbers. The states checked
    are tallied in `work`; a search that finds no path pays its whole budget."""
    path = _search(start, goal, is_valid, limits, seed, max_checks, planner)
    if work is not None:
        work.collision_checks += max_checks if path is None else path.checks
    return path


def _search(
    start: np.ndarray,
    goal: np.ndarray,
    is_valid: StateValidity,
    limits: Limits,
    seed: int,
    max_checks: int,
    planner: str,
) -> JointPath | None:
    """`plan`'s search: a straight move where it is free, else OMPL within the budget."""
    started = time.perf_counter()
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    counted = _Counted(is_valid)
    if not (counted(start) and counted(goal)):
        return None
    dof = len(start)
    if segment_valid(start, goal, counted, RESOLUTION):  # the common case: a straight move
        elapsed = time.perf_counter() - started
        return JointPath(np.stack([start, goal]), elapsed, "direct", counted.calls)
    _seed_ompl(seed)
    space = ob.RealVectorStateSpace(dof)
    bounds = ob.RealVectorBounds(dof)
    for i in range(dof):
        bounds.setLow(i, float(limits.lower[i]))
        bounds.setHigh(i, float(limits.upper[i]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    setup.setStateValidityChecker(lambda s: counted(np.array([s[i] for i in range(dof)])))
    si = setup.getSpaceInformation()
    si.setStateValidityCheckingResolution(RESOLUTION / space.getMaximumExtent())
    setup.setPlanner(PLANNERS[planner](si))
    setup.setStartAndGoalStates(_state(si, start), _state(si, goal))
    while counted.calls < max_checks:
        if not (setup.solve(counted.until(max_checks)) and setup.haveExactSolutionPath()):
            break
        left = max_checks - counted.calls
        setup.simplifySolution(counted.until(counted.calls + int(left * SIMPLIFY_FRACTION)))
        path = setup.getSolutionPath()
        waypoints = np.array(
            [[path.getState(k)[i] for i in range(dof)] for k in range(path.getStateCount())]
        )
        waypoints[0], waypoints[-1] = start, goal
        # Edges checked every RESOLUTION can clip a padding between two checks (1 path in ~12
        # around tests/test_motion.py's box): re-check finely, and search again if one did.
        if path_valid(waypoints, counted, FINE_RESOLUTION):
            log.debug("OMPL %s (seed %d): a path, %d states checked", planner, seed, counted.calls)
            return JointPath(waypoints, time.perf_counter() - started, planner, counted.calls)
        setup.clear()
    log.debug("OMPL %s (seed %d): no path in %d checked states", planner, seed, counted.calls)
    return None


def segment_valid(a: np.ndarray, b: np.ndarray, is_valid: StateValidity, step: float) -> bool:
    """Every state on the straight segment a -> b, at most `step` rad apart, is valid."""
    count = max(int(np.ceil(np.max(np.abs(b - a)) / step)), 1)
    return all(is_valid(a + (b - a) * s) for s in np.linspace(0.0, 1.0, count + 1)[1:])


def path_valid(waypoints: np.ndarray, is_valid: StateValidity, step: float) -> bool:
    pairs = zip(waypoints[:-1], waypoints[1:], strict=True)
    return all(segment_valid(a, b, is_valid, step) for a, b in pairs)


def _progress(t: np.ndarray, peak: float, accel: float, duration: float) -> np.ndarray:
    """Progress 0..1 at times t of a rest-to-rest trapezoid (or triangle) profile."""
    ramp = peak / accel
    up = 0.5 * accel * t**2
    cruise = 0.5 * accel * ramp**2 + peak * (t - ramp)
    down = 1.0 - 0.5 * accel * (duration - t) ** 2
    return np.where(t < ramp, up, np.where(t > duration - ramp, down, cruise))


def time_parametrise(
    waypoints: np.ndarray, limits: Limits, *, speed: float = 1.0, dt: float = SAMPLE_DT
) -> ArmTrajectory:
    """Rest at each waypoint, trapezoidal in between; no joint exceeds `speed` x its limits.

    Simplified paths have few corners, so stopping at them costs little and keeps the motion
    predictable: the arm moves along exactly the straight segments that were checked.
    """
    times, positions = [0.0], [np.asarray(waypoints[0], dtype=float)]
    for a, b in zip(waypoints[:-1], waypoints[1:], strict=True):
        delta = np.abs(b - a)
        if np.max(delta) < 1e-9:
            continue
        moving = delta > 1e-12
        # progress s in [0, 1]: joint j moves delta_j * s, so s' and s'' are bounded by the
        # tightest joint
        peak = float(np.min(speed * limits.velocity[moving] / delta[moving]))
        accel = float(np.min(speed * limits.acceleration[moving] / delta[moving]))
        if peak**2 / accel >= 1.0:  # never reaches full speed: a triangle
            peak = float(np.sqrt(accel))
        duration = 1.0 / peak + peak / accel
        t = np.arange(1, int(np.ceil(duration / dt)) + 1) * dt
        t[-1] = duration
        positions.extend(a + np.outer(_progress(t, peak, accel, duration), b - a))
        times.extend(times[-1] + t)
    return ArmTrajectory(np.asarray(times), np.asarray(positions))


def time_parametrise_line(
    waypoints: np.ndarray,
    limits: Limits,
    *,
    length: float,
    tool_speed: float,
    dt: float = SAMPLE_DT,
) -> ArmTrajectory:
    """A straight tool segment of `length` metres, sampled at equal steps along the tool's line
    (as `ik.straight_line` gives it), at a steady `tool_speed`, as the continuous servo slides
    its target along the same lines (planning/pace.py): one way into contact and up for every
    strategy. Slower only where a joint would pass its velocity limit on the steepest step."""
    if len(waypoints) < 2 or np.max(np.abs(waypoints[-1] - waypoints[0])) < 1e-9:
        return ArmTrajectory(np.array([0.0, dt]), np.stack([waypoints[0], waypoints[0]]))
    steps = len(waypoints) - 1
    # joint travel per unit of progress along the line, on its steepest step
    slope = np.max(np.abs(np.diff(waypoints, axis=0)), axis=0) * steps
    duration = max(length / tool_speed, float(np.max(slope / limits.velocity)))
    t = np.append(np.arange(0.0, duration, dt), duration)
    along = np.linspace(0.0, 1.0, steps + 1)
    positions = np.stack(
        [np.interp(t / duration, along, waypoints[:, j]) for j in range(7)], axis=1
    )
    return ArmTrajectory(t, positions)
