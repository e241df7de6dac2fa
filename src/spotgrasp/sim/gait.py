"""Spot's body sway while it walks: roll, pitch and heave at the gait's rates. Pure numpy.

A trotting quadruped swings its body once per stride: it rolls towards the diagonal pair of
feet in support, once each way per stride, and it dips and pitches at every footfall, twice per
stride. Spot's black-box base glides on planar joints, so this adds what the legs would do to
the body, and with it to the arm, its cameras and the gripper. Standing, Spot is still.

No source gives Spot's sway; every number here is a named estimate (docs/robot.md), scaled by
the scene's `noise.sway` for the sensitivity sweep. The amplitude follows the gait's effort:
the body's speed as a share of its limits (walking or turning), so Spot slowing to a stop
sways less and less.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# Estimates (no source; docs/robot.md): a trot's stride rate is ~1.5-2 Hz for a robot of Spot's
# size; at full speed the body rolls ~1.5 deg, pitches ~1 deg and heaves ~1 cm.
STRIDE_RATE = 1.75  # Hz
ROLL_AMPLITUDE = math.radians(1.5)  # rad, once per stride
PITCH_AMPLITUDE = math.radians(1.0)  # rad, at every footfall (twice per stride)
HEAVE_AMPLITUDE = 0.01  # m, at every footfall


@dataclass(frozen=True)
class Sway:
    """The body's offset from its standing pose: heave (m, up), roll and pitch (rad)."""

    heave: float = 0.0
    roll: float = 0.0
    pitch: float = 0.0

    def as_array(self) -> np.ndarray:
        """In the order of the URDF's sway joints: heave, pitch, roll."""
        return np.array([self.heave, self.pitch, self.roll])


class Gait:
    """The phase of Spot's stride and the sway it gives the body; `scale` 0 turns it off."""

    def __init__(self, scale: float = 1.0):
        self.scale = scale
        self.phase = 0.0  # rad of the stride cycle

    def update(self, effort: float, dt: float) -> Sway:
        """Advance one step with the body at `effort` (0 standing, 1 at its speed limit)."""
        effort = float(np.clip(effort, 0.0, 1.0)) * self.scale
        if effort > 0.0:
            self.phase = (self.phase + 2.0 * math.pi * STRIDE_RATE * dt) % (2.0 * math.pi)
        return Sway(
            heave=effort * HEAVE_AMPLITUDE * math.sin(2.0 * self.phase),
            roll=effort * ROLL_AMPLITUDE * math.sin(self.phase),
            pitch=effort * PITCH_AMPLITUDE * math.cos(2.0 * self.phase),
        )
