"""Objects that move (scene key `objects[i].motion`): a drive carries the object along the floor
at the scene's velocity for its window, then lets it rest, as a child pulling a bear on a
string would. The drive pulls the object's base point with a bounded force (friction still
acts, the object can be pushed and can tip), so a gripper can take it away: once the object is
lifted LET_GO_LIFT off the floor, the drive lets go for good. It is invisible: perception sees
the object move, not what moves it.
"""

from __future__ import annotations

import numpy as np
import pybullet
from pybullet_utils.bullet_client import BulletClient

from spotgrasp.config import Motion

DRIVE_FORCE = 10.0  # N at most: drags a 0.25 kg plush (friction 1.2: 2.9 N), gives to a gripper
LET_GO_LIFT = 0.02  # m the object's lowest point rises above its rest before the drive lets go


class Carrier:
    """The drive of one moving object, from the run's start (`start`, simulated seconds)."""

    def __init__(self, client: BulletClient, body: int, motion: Motion, start: float):
        self.client, self.body, self.motion = client, body, motion
        self.start = start
        low, high = client.getAABB(body)
        self.rest_z = low[2]
        base = np.array([(low[0] + high[0]) / 2, (low[1] + high[1]) / 2, low[2]])
        position, orientation = client.getBasePositionAndOrientation(body)
        inverse = client.invertTransform(position, orientation)
        in_body = client.multiplyTransforms(*inverse, base.tolist(), (0, 0, 0, 1))[0]
        self.origin = base
        self.constraint: int | None = client.createConstraint(
            body, -1, -1, -1, pybullet.JOINT_POINT2POINT, (0, 0, 0), in_body, base.tolist()
        )
        client.changeConstraint(self.constraint, base.tolist(), maxForce=DRIVE_FORCE)

    def offset(self, now: float) -> np.ndarray:
        """How far the drive has carried the object by `now` (m, in the world's frame)."""
        carried = np.clip(now - self.start - self.motion.start_s, 0.0, self.motion.duration_s)
        return np.array([*self.motion.velocity, 0.0]) * carried

    @property
    def driving(self) -> bool:
        return self.constraint is not None

    def update(self, now: float) -> None:
        """Before a physics step: pull towards where the path is now, or let go for good once
        the window has passed or the object is lifted."""
        if self.constraint is None:
            return
        lifted = self.client.getAABB(self.body)[0][2] - self.rest_z > LET_GO_LIFT
        ended = now - self.start >= self.motion.start_s + self.motion.duration_s
        if lifted or ended:
            self.client.removeConstraint(self.constraint)
            self.constraint = None
            return
        pivot = (self.origin + self.offset(now)).tolist()
        self.client.changeConstraint(self.constraint, pivot, maxForce=DRIVE_FORCE)
