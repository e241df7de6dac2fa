"""What the world's judge decides (DESIGN §6): its thresholds and its verdict on a run.

The simulator gathers the evidence from physics every step of the run (sim/judge.py); this
module says what the evidence means, so that the world in-process and the simulator served to
a Spot client (serve-spot) judge alike, and a strategy's own report of success counts for
nothing.
"""

from __future__ import annotations

from dataclasses import dataclass, field

LIFT_SUCCESS = 0.10  # m the target's lowest point rises above the floor it rested on (DESIGN §1)
HOLD_SUCCESS = 1.0  # s held at that height, touched by the hand alone (DESIGN §1)
DISTURBED = 0.05  # m another object may move before the run fails (DESIGN §3.5)
TOLERANCE = 1e-9  # s: a hold of HOLD_SUCCESS counted in whole physics steps


@dataclass(frozen=True)
class Verdict:
    """The world's evidence on one run (true poses and contacts: for scoring only)."""

    lift_m: float  # highest lift of the target's lowest point above its rest at the run's start
    held_s: float  # longest time held at >= LIFT_SUCCESS, touched by the hand alone
    holding: bool  # held that way now: the hold may yet reach HOLD_SUCCESS
    moved_m: dict[str, float] = field(default_factory=dict)  # other objects' max displacement
    # Spot's true speed when the fingers closed on the target for its longest hold (m/s)
    closed_at_speed_mps: float | None = None

    @property
    def lifted(self) -> bool:
        """The target was lifted and held for HOLD_SUCCESS."""
        return self.held_s >= HOLD_SUCCESS - TOLERANCE

    @property
    def undecided(self) -> bool:
        """Held now and not yet for long enough: physics must run on before the verdict."""
        return self.holding and not self.lifted

    def disturbed(self) -> str | None:
        """`disturbed_<name>` of the object moved farthest beyond DISTURBED, else None."""
        worst = max(self.moved_m, key=self.moved_m.__getitem__, default=None)
        if worst is None or self.moved_m[worst] <= DISTURBED:
            return None
        return f"disturbed_{worst}"

    @property
    def success(self) -> bool:
        return self.lifted and self.disturbed() is None

    @property
    def base_speed_at_close_mps(self) -> float | None:
        """Spot's true speed when the fingers closed on the grasp that lifted; None if none
        did."""
        if not self.lifted or self.closed_at_speed_mps is None:
            return None
        return round(self.closed_at_speed_mps, 4)

    def failure(self, reported: str | None) -> str | None:
        """None on success; else the strategy's `reported` reason where it gave one (why it
        did not lift), else what the world saw: another object pushed, the target lifted
        halfway and let go (grasp_slipped) or never lifted (grasp_missed)."""
        if self.success:
            return None
        if reported is not None:
            return reported
        if (disturbed := self.disturbed()) is not None:
            return disturbed
        return "grasp_slipped" if self.lift_m >= LIFT_SUCCESS / 2 else "grasp_missed"

    def to_json(self) -> dict:
        return {
            "lift_m": round(self.lift_m, 4),
            "held_s": round(self.held_s, 4),
            "moved_m": {name: round(metres, 4) for name, metres in self.moved_m.items()},
            "base_speed_at_close_mps": self.base_speed_at_close_mps,
        }
