"""Success by physics (DESIGN §1): the object rose >= 0.10 m above where it lay and stayed that
high for >= 1 s of simulated time, held by friction alone. Reads ground truth, for scoring only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from spotgrasp.geometry import Pose

LIFT_SUCCESS = 0.10  # m above where it lay (DESIGN §1)
HOLD_SUCCESS = 1.0  # s held at that height (DESIGN §1)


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
