"""The planning scene: what the robot believes, in its own pybullet client, for collision checks.

It holds the floor, Spot's body, the arm with its gripper, the estimated target as a padded
box and every other perceived object as a box grown by a clearance — never the true world
(DESIGN §1). Spot's body and legs are not checked against the other objects: where Spot stands
is the base goal's choice (planning/base.py), the planning scene is the arm's.
`collision_fn` returns a plain `is_valid(q) -> bool` closure (pybullet-planning's factory
pattern) for IK and the motion planner, which stay free of pybullet. Self-collision uses link
pairs precomputed once: adjacent links and links that touch in the zero and home poses are
excluded, every other pair is checked.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np
import pybullet

from spotgrasp.geometry import SE2, Pose
from spotgrasp.sim.client import Sim
from spotgrasp.sim.robot import (
    ARM_JOINTS,
    BASE_JOINTS,
    BASE_LINKS,
    BODY_LINK,
    FINGER_JOINTS,
    FINGER_OPEN,
    GRIPPER_LINKS,
    HOME_POSE,
    SWAY_JOINTS,
    URDF_PATH,
)

# The arm must keep this far above the floor: 2 cm of belief error in Spot's height and the
# arm's sag under load (the report's arm dug into the floor, FACTS §5).
FLOOR_CLEARANCE = 0.02
OBJECT_PADDING = 0.02  # m around the estimated object box: localisation error (FACTS §5 Table 5.3)
FLOOR_THICKNESS = 0.1  # m: a slab whose top is the floor plus clearance
# m the arm, fingers and wrist camera (inside the bracelet's hull) keep from every other
# perceived object, beyond its estimated extent: the arm's tracking error under the servo's
# 1.5 cm arrival tolerance plus a margin for the extent seen from one side.
OBSTACLE_CLEARANCE = 0.03


class PlanningScene:
    """Floor + robot + the estimated target + the other perceived objects; its base pose
    follows the robot's odometry."""

    def __init__(self) -> None:
        self.sim = Sim(renderer="tiny")
        client = self.sim.client
        self.robot = client.loadURDF(
            str(URDF_PATH), useFixedBase=True, flags=pybullet.URDF_USE_SELF_COLLISION
        )
        infos = [client.getJointInfo(self.robot, i) for i in range(client.getNumJoints(self.robot))]
        joint = {info[1].decode(): info[0] for info in infos}
        self.links = {info[12].decode(): info[0] for info in infos}
        self._arm = [joint[name] for name in ARM_JOINTS]
        self._base = [joint[name] for name in BASE_JOINTS]
        self._sway = [joint[name] for name in SWAY_JOINTS]
        body = client.getLinkState(self.robot, self.links[BODY_LINK], computeForwardKinematics=True)
        self._standing_height = body[4][2]  # every joint at zero: Spot standing at the origin
        for name in FINGER_JOINTS:
            client.resetJointState(self.robot, joint[name], FINGER_OPEN)
        half = [50.0, 50.0, FLOOR_THICKNESS / 2]
        slab = client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half)
        self.floor = client.createMultiBody(
            0.0, slab, basePosition=(0.0, 0.0, FLOOR_CLEARANCE - FLOOR_THICKNESS / 2)
        )
        self.object: int | None = None
        self.obstacles: list[int] = []
        self._legs = {self.links.get(name, -1) for name in BASE_LINKS}
        self._gripper = {self.links[name] for name in GRIPPER_LINKS}
        # Filtered in pybullet itself, so the narrow phase never computes them (~2x faster).
        for a, b in self._always_touching(infos):
            client.setCollisionFilterPair(self.robot, self.robot, a, b, 0)
        for leg in self._legs:
            client.setCollisionFilterPair(self.robot, self.floor, leg, -1, 0)

    def close(self) -> None:
        self.sim.close()

    def __enter__(self) -> PlanningScene:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def set_base(self, base: SE2 | Pose) -> None:
        """Where odometry says Spot's body is: a stance (SE(2), standing level) or the whole
        6-DoF body pose (as it sways)."""
        if isinstance(base, SE2):
            planar, sway = (base.x, base.y, base.yaw), (0.0, 0.0, 0.0)
        else:
            roll, pitch, yaw = base.rotation.as_euler("xyz")  # Rz(yaw) Ry(pitch) Rx(roll)
            x, y, z = base.position
            planar, sway = (x, y, yaw), (z - self._standing_height, pitch, roll)
        for index, value in zip(self._base + self._sway, planar + sway, strict=True):
            self.sim.client.resetJointState(self.robot, index, float(value))

    def set_object(
        self, *, centre: np.ndarray, half_extents: np.ndarray, yaw: float, padding: float
    ) -> None:
        """The estimated target as a yawed box, grown by `padding` on every side."""
        self.clear_object()
        self.object = self._box(centre, np.asarray(half_extents, dtype=float) + padding, yaw)

    def set_obstacles(self, boxes: Iterable[tuple[np.ndarray, np.ndarray]]) -> None:
        """The other perceived objects, each an upright (centre, half extents) box, replacing
        the last ones; grown by OBSTACLE_CLEARANCE. Spot's body and legs ignore them."""
        client = self.sim.client
        for body in self.obstacles:
            client.removeBody(body)
        self.obstacles = []
        for centre, half_extents in boxes:
            body = self._box(centre, np.asarray(half_extents, dtype=float) + OBSTACLE_CLEARANCE)
            for link in self._legs:
                client.setCollisionFilterPair(self.robot, body, link, -1, 0)
            self.obstacles.append(body)

    def _box(self, centre: np.ndarray, half: np.ndarray, yaw: float = 0.0) -> int:
        client = self.sim.client
        shape = client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half.tolist())
        quaternion = pybullet.getQuaternionFromEuler((0.0, 0.0, yaw))
        return client.createMultiBody(
            0.0, shape, basePosition=list(centre), baseOrientation=quaternion
        )

    def clear_object(self) -> None:
        if self.object is not None:
            self.sim.client.removeBody(self.object)
            self.object = None

    def set_arm(self, q: Iterable[float]) -> None:
        for index, value in zip(self._arm, q, strict=True):
            self.sim.client.resetJointState(self.robot, index, float(value))

    def link_position(self, link: str) -> np.ndarray:
        state = self.sim.client.getLinkState(
            self.robot, self.links[link], computeForwardKinematics=True
        )
        return np.asarray(state[4])

    def collision_fn(self, *, touch_object: bool = False) -> Callable[[np.ndarray], bool]:
        """`is_valid(q)`: no self-collision, arm above the floor's clearance, clear of the object.

        With `touch_object` the gripper may touch the object (grasp approach and lift).
        """
        depth = self.penetration_fn(touch_object=touch_object)
        return lambda q: depth(q) is None

    def penetration_fn(self, *, touch_object: bool = False) -> Callable[[np.ndarray], float | None]:
        """`depth(q)`: how deep (m) the worst forbidden contact goes, None when there is none. A
        controlled arm can end a hair inside a contact that its commanded states cleared; a step
        that goes no deeper is a step out of it."""
        client, robot = self.sim.client, self.robot
        allowed = {(self.object, link) for link in self._gripper} if touch_object else set()

        def depth(q: np.ndarray) -> float | None:
            self.set_arm(q)
            client.performCollisionDetection()
            distances = [
                contact[8]
                for contact in client.getContactPoints(robot)
                if (contact[2], contact[3]) not in allowed
            ]
            return max(0.0, -min(distances)) if distances else None

        return depth

    def _always_touching(self, infos: list[tuple]) -> set[tuple[int, int]]:
        """Pairs to skip: parent-child links, and links that touch in the zero and home poses."""
        client = self.sim.client
        pairs = {(min(i[0], i[16]), max(i[0], i[16])) for i in infos}
        for pose in (np.zeros(len(ARM_JOINTS)), np.asarray(HOME_POSE)):
            self.set_arm(pose)
            client.performCollisionDetection()
            for contact in client.getContactPoints(bodyA=self.robot, bodyB=self.robot):
                pairs.add((min(contact[3], contact[4]), max(contact[3], contact[4])))
        return pairs
