"""Spot's odometry, drifting from the truth as it walks.

Spot's odometry fuses leg kinematics with visual odometry; over a walk its error grows with the
distance walked. The model: each step's displacement is measured with an error of `rate` times
its length, in a direction drawn once per run in the body frame, and its heading with
HEADING_SHARE x `rate` radians per metre walked, the sign drawn once too
(`noise.odometry_drift`: 0.01 is 1 cm and 0.29 deg per metre; the heading's error adds to the
position's as Spot walks on). The rate and the share are estimates, not measurements of Spot's;
the rate is swept in `bench sensitivity`. Everything the robot reports of itself (its pose,
its camera poses, its velocity) and every goal it walks to is in the odometry frame; only the
world's judge and the recordings' truth see the world frame. At rate 0 odometry is the truth.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from spotgrasp.geometry import SE2, Pose
from spotgrasp.sim.cameras import CameraFrame

HEADING_SHARE = 0.5  # rad of heading error per metre walked, per unit of `rate`
IDENTITY = SE2(0.0, 0.0, 0.0)


def inverse(pose: SE2) -> SE2:
    """The planar transform that undoes `pose`."""
    return IDENTITY.relative_to(pose)


class Odometry:
    """The odometry frame's offset from the world's (odom_T_world), integrated step by step."""

    def __init__(self, rate: float, rng: np.random.Generator, start: SE2):
        self.rate = rate
        bearing = float(rng.uniform(-math.pi, math.pi))
        self._direction = (math.cos(bearing), math.sin(bearing))
        self._turn = 1.0 if rng.random() < 0.5 else -1.0
        self._true = start
        self._odom = start

    def update(self, true: SE2) -> None:
        """Take in the body's true planar pose after a step."""
        if self.rate == 0.0:
            return
        moved = true.relative_to(self._true)
        error = self.rate * math.hypot(moved.x, moved.y)
        measured = SE2(
            moved.x + error * self._direction[0],
            moved.y + error * self._direction[1],
            moved.yaw + self._turn * HEADING_SHARE * error,
        )
        self._odom, self._true = self._odom.compose(measured), true

    @property
    def error(self) -> SE2:
        """odom_T_world: where the world's origin is in the odometry frame."""
        return self._odom.compose(inverse(self._true))

    def planar(self, true: SE2) -> SE2:
        """A true planar pose as odometry has it."""
        return true if self.rate == 0.0 else self.error.compose(true)

    def pose(self, true: Pose) -> Pose:
        """A true 6-DoF pose (a link's) as odometry has it."""
        return true if self.rate == 0.0 else self.error.to_pose(0.0) @ true

    def frame(self, frame: CameraFrame) -> CameraFrame:
        """A frame rendered where the camera truly is, posed as odometry has it."""
        if self.rate == 0.0:
            return frame
        return replace(
            frame, image_pose=self.pose(frame.image_pose), depth_pose=self.pose(frame.depth_pose)
        )

    def velocity(self, true: np.ndarray) -> np.ndarray:
        """A true (vx, vy, yaw rate) in the world frame, in the odometry frame."""
        if self.rate == 0.0:
            return true
        c, s = math.cos(self.error.yaw), math.sin(self.error.yaw)
        return np.array([c * true[0] - s * true[1], s * true[0] + c * true[1], true[2]])
