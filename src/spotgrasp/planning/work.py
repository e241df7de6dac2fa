"""What a search did, counted: IK iterations and collision checks. Spot CORE pays for each on
the simulated clock (tasks/compute.py `ComputeClock.search`), so a search that finds nothing
pays for everything it tried, and one that finds its answer at once pays little."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np


@dataclass
class Work:
    """A running tally; a search adds to the one it is handed."""

    ik_iterations: int = 0  # damped-least-squares iterations (ik.dls_step)
    collision_checks: int = 0  # arm states checked in the planning scene, OMPL's included

    def counted(self, is_valid: Callable[[np.ndarray], bool]) -> Callable[[np.ndarray], bool]:
        """`is_valid`, each call tallied as a collision check."""

        def check(q: np.ndarray) -> bool:
            self.collision_checks += 1
            return is_valid(q)

        return check

    def snapshot(self) -> Work:
        return replace(self)

    def since(self, before: Work) -> Work:
        """The work done since `before` (a snapshot of this tally)."""
        return Work(
            self.ik_iterations - before.ik_iterations,
            self.collision_checks - before.collision_checks,
        )

    def add(self, other: Work) -> None:
        self.ik_iterations += other.ik_iterations
        self.collision_checks += other.collision_checks
