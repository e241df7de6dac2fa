"""Success by physics (DESIGN §1, §6): the world's judge decides it (spotgrasp/verdict.py),
outside every strategy. A strategy sees only what its robot senses, and what it reports is a
claim: `judged` replaces its success, its lift and the others' displacement by the judge's.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Protocol, TypeVar

from spotgrasp.geometry import Pose
from spotgrasp.robot import RobotLost
from spotgrasp.verdict import Verdict


class Judge(Protocol):
    """Ground truth, beside the robot a strategy drives: the world itself in-process, the
    simulator's judge service over serve-spot."""

    def object_pose(self, name: str) -> Pose: ...

    def verdict(self) -> Verdict:
        """The world's judge on the run so far."""
        ...


class JudgedResult(Protocol):
    success: bool
    failure: str | None
    grasp_time_s: float | None
    lift_height_m: float
    moved_m: dict[str, float]
    judge: Verdict | None


Result = TypeVar("Result", bound=JudgedResult)


def judged(result: Result, judge: Judge, step: Callable[[], None]) -> Result:
    """`result`, a strategy's claim, as the world's judge decides it. A hold the strategy left
    undecided is watched on, physics running under the robot's last commands (`step`), until
    it is held for HOLD_SUCCESS or let go. Success, the lift and the others' displacement are
    the judge's; a failure keeps the strategy's reason where it gave one. A judge lost with the
    link (over serve-spot) leaves no success."""
    try:
        verdict = judge.verdict()
        while verdict.undecided:
            step()
            verdict = judge.verdict()
    except RobotLost as lost:
        return replace(
            result, success=False, failure=result.failure or lost.reason, grasp_time_s=None
        )
    return replace(
        result,
        success=verdict.success,
        failure=verdict.failure(result.failure),
        grasp_time_s=result.grasp_time_s if verdict.success else None,
        lift_height_m=verdict.lift_m,
        moved_m=verdict.to_json()["moved_m"],
        judge=verdict,
    )
