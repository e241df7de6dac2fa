"""The sequential strategy: detect with the wrist camera, walk with the arm still, stop,
re-detect with every camera, plan from where Spot stands, grasp (the stationary grasp after a
walk). If Spot stopped where the grasp is out of reach or out of view, a short corrective walk.
"""

from __future__ import annotations

from dataclasses import dataclass

from spotgrasp.robot import CAMERA_NAMES
from spotgrasp.strategies.session import DynamicGraspResult, Session


@dataclass(frozen=True)
class SequentialPreset:
    """The sequential strategy's tuning."""

    max_corrections: int = 2  # short walks when the grasp is out of reach where Spot stopped
    corrected: tuple[str, ...] = ("unreachable", "not_detected", "no_depth")  # failures walked off


SEQUENTIAL = SequentialPreset()


def run_sequential(session: Session, preset: SequentialPreset = SEQUENTIAL) -> DynamicGraspResult:
    """Detect, walk, stop, re-detect, plan from standing, grasp; correct the walk where the
    stationary grasp failed for a reason a nearer stance may cure."""
    estimate = session.look_from_nearer(session.first_look())
    if isinstance(estimate, str):
        return session.finish(estimate)
    for _ in range(1 + preset.max_corrections):
        goal = session.reachable_goal(estimate)
        if goal is None:
            return session.finish("unreachable")
        session.clock.enter("walk")
        if not session.walk(goal):
            return session.finish("base_timeout")
        static = session.grasp_from_here(CAMERA_NAMES)
        if static.success or static.failure not in preset.corrected:
            break
    return session.finish_static(static)
