"""The two-stage strategy, the report's method: while Spot walks to the proximity rule's goal,
the arm moves to hover above the object point, planned for that goal and timed to arrive with
Spot (the report's requirement 5), open loop; Spot stops, the front cameras re-detect, and the
second stage grasps from the hover.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from spotgrasp.geometry import SE2, Pose
from spotgrasp.planning import ik, motion
from spotgrasp.planning.base import REPORT_HEADING_OFFSET, clear_goal, walk_time
from spotgrasp.planning.grasp_plan import body_matrix
from spotgrasp.planning.grasps import ObjectEstimate, object_top
from spotgrasp.robot import DEFAULT_BASE_LIMITS, ArmTrajectory, CameraName
from spotgrasp.strategies.session import DynamicGraspResult, Session


@dataclass(frozen=True)
class TwoStagePreset:
    """The two-stage strategy's tuning (its stand-off is the run's, `--standoff`)."""

    hover: float = 0.15  # m above the object's top: the report's artificial object point (FACTS §5)
    hover_turns: tuple[float, ...] = (0.0, math.pi / 2, -math.pi / 2, math.pi)  # tool yaws tried
    heading_offset: float = REPORT_HEADING_OFFSET  # rad: the report's heading at its goal
    second_stage: tuple[CameraName, ...] = ("spot_left", "spot_right")  # cameras that re-detect


TWO_STAGE = TwoStagePreset()


def run_two_stage(session: Session, preset: TwoStagePreset = TWO_STAGE) -> DynamicGraspResult:
    """The hover planned for the goal, sent with the walk, open loop; then the stationary grasp."""
    estimate = session.look_from_nearer(session.first_look())
    if isinstance(estimate, str):
        return session.finish(estimate)
    robot = session.robot
    start = robot.base_pose()
    keepouts = session.obstacles.keepouts(target=estimate.position)
    goal = clear_goal(
        start,
        estimate.position[:2],
        keepouts,
        standoff=session.standoff,
        heading_offset=preset.heading_offset,
    )
    hover = _hover_trajectory(session, preset, estimate, start, goal)
    if hover is None:
        return session.finish("unreachable")
    session.clock.enter("walk")
    # both are sent together, timed to arrive together
    session.executor.send("arm", lambda: robot.command_arm(hover))
    if not session.walk(goal):
        return session.finish("base_timeout")
    return session.finish_static(session.grasp_from_here(preset.second_stage))


def _hover_trajectory(
    session: Session, preset: TwoStagePreset, estimate: ObjectEstimate, start: SE2, goal: SE2
) -> ArmTrajectory | None:
    """The first stage's arm motion: tool pointing down `preset.hover` above the object (above
    its top: the report's point was on the object's surface), planned as if Spot will stand
    exactly at `goal`, stretched to last as long as the walk; usable after its cost (Spot
    stands)."""
    hover, seconds = session.executor.compute.run_search(
        session.planner.work, lambda: _plan_hover(session, preset, estimate, start, goal)
    )
    session.executor.think(seconds)
    return hover


def _plan_hover(
    session: Session, preset: TwoStagePreset, estimate: ObjectEstimate, start: SE2, goal: SE2
) -> ArmTrajectory | None:
    """The hover trajectory, or None; its work tallied in the planner's."""
    point = np.array([*estimate.position[:2], object_top(estimate) + preset.hover])
    down = Pose.from_matrix(np.diag([1.0, -1.0, -1.0, 1.0]))  # tool z pointing at the floor
    ray = math.atan2(point[1] - goal.y, point[0] - goal.x)
    planner = session.planner
    free = planner.prepare(estimate, goal)
    q_now = session.robot.arm_positions()
    solutions: list[np.ndarray] = []
    for turn in preset.hover_turns:
        tool = SE2(0.0, 0.0, ray + turn).to_pose(0.0) @ down
        solutions = ik.solve(
            session.chain,
            body_matrix(session.chain, goal, Pose(point, tool.quaternion)),
            limits=session.limits,
            is_valid=free,
            seeds=[q_now],
            rng=planner.rng,
            reference=q_now,
            work=planner.work,
        )
        if solutions:
            break
    if not solutions:
        return None
    path = motion.plan(
        q_now, solutions[0], free, session.limits, seed=planner.ompl_seed(), work=planner.work
    )
    if path is None:
        return None
    trajectory = motion.time_parametrise(path.waypoints, session.limits)
    duration = walk_time(start, goal, DEFAULT_BASE_LIMITS)
    stretch = max(duration / max(trajectory.duration, 1e-6), 1.0)
    return ArmTrajectory(trajectory.times * stretch, trajectory.positions)
