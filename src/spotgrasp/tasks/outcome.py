"""Success by physics (DESIGN §1): the object rose >= 0.10 m above where it lay and stayed that
high for >= 1 s of simulated time, held by friction alone, and no other object was pushed more
than 5 cm (DESIGN §3.5). Reads ground truth, for scoring only.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, replace
from typing import Protocol, TypeVar

import numpy as np

from spotgrasp.config import SceneConfig
from spotgrasp.geometry import Pose

LIFT_SUCCESS = 0.10  # m above where it lay (DESIGN §1)
HOLD_SUCCESS = 1.0  # s held at that height (DESIGN §1)
DISTURBED = 0.05  # m another object may move before the run fails (DESIGN §3.5)


class Judge(Protocol):
    """Ground truth, beside the robot a strategy drives: the world itself in-process, the
    simulator's judge service over serve-spot."""

    @property
    def time(self) -> float: ...

    def object_pose(self, name: str) -> Pose: ...


@dataclass
class LiftWatch:
    """Follows the target's true height while the arm lifts and holds it."""

    judge: Judge
    name: str
    rest_z: float = 0.0
    held_since: float | None = None
    held_for: float = 0.0
    peak: float = 0.0

    @classmethod
    def start(cls, judge: Judge, name: str) -> LiftWatch:
        return cls(judge, name, rest_z=float(judge.object_pose(name).position[2]))

    def height(self) -> float:
        return float(self.judge.object_pose(self.name).position[2]) - self.rest_z

    def update(self) -> None:
        """Call every physics step of the lift and the hold."""
        height = self.height()
        self.peak = max(self.peak, height)
        if height >= LIFT_SUCCESS:
            if self.held_since is None:
                self.held_since = self.judge.time
            self.held_for = self.judge.time - self.held_since
        else:
            self.held_since, self.held_for = None, 0.0

    @property
    def success(self) -> bool:
        return self.held_for >= HOLD_SUCCESS - 1e-9

    def failure(self) -> str | None:
        """None on success; grasp_slipped if it rose and fell, grasp_missed if it never rose."""
        if self.success:
            return None
        return "grasp_slipped" if self.peak >= LIFT_SUCCESS / 2 else "grasp_missed"


@dataclass(frozen=True)
class DisturbanceJudge:
    """How far every object other than the target moved during a run (true poses: for
    scoring only); a run that pushed one more than DISTURBED fails (DESIGN §3.5, §6)."""

    judge: Judge
    rest: dict[str, np.ndarray]  # name -> true centre when the run began

    @classmethod
    def start(cls, judge: Judge, others: Iterable[str]) -> DisturbanceJudge:
        """Watch the objects named `others` (every one in the scene but the target)."""
        return cls(judge, {name: judge.object_pose(name).position.copy() for name in others})

    def moved(self) -> dict[str, float]:
        """Metres each other object's centre moved since the start."""
        return {
            name: float(np.linalg.norm(self.judge.object_pose(name).position - rest))
            for name, rest in self.rest.items()
        }

    def failure(self) -> str | None:
        """`disturbed_<name>` of the object moved farthest beyond DISTURBED, else None."""
        moved = self.moved()
        worst = max(moved, key=moved.__getitem__, default=None)
        if worst is None or moved[worst] <= DISTURBED:
            return None
        return f"disturbed_{worst}"


def others_than_target(scene: SceneConfig) -> list[str]:
    """The objects whose disturbance is judged: every one in the scene but the target."""
    return [item.name for item in scene.objects if item.name != scene.target]


class JudgedResult(Protocol):
    success: bool
    failure: str | None
    grasp_time_s: float | None
    moved_m: dict[str, float]


Result = TypeVar("Result", bound=JudgedResult)


def judge_disturbance(result: Result, judge: DisturbanceJudge) -> Result:
    """`result` with how far each other object moved; a success that pushed one more than
    DISTURBED becomes a `disturbed_<name>` failure (a failed run keeps its first reason)."""
    moved = {name: round(metres, 4) for name, metres in judge.moved().items()}
    failure = judge.failure()
    if not result.success or failure is None:
        return replace(result, moved_m=moved)
    return replace(result, success=False, failure=failure, grasp_time_s=None, moved_m=moved)
