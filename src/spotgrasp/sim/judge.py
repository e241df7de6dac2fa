"""The world's judge (DESIGN §6): watches the true world every physics step of a run, whatever
drives the robot, and gathers the evidence its verdict is made from (spotgrasp/verdict.py).

The target's lift is its lowest point (its bounding box's floor) above where that point rested
when the run began; it is held while only the hand touches it (the gripper and the wrist link
it is mounted on, sim/robot.py HAND_LINKS: no floor, no other object, no other part of the
robot). Every other object's displacement is its largest over the run, so one pushed aside and
back still counts; one the scene moves (sim/carrier.py) is measured from where it was carried
to. The fingers have closed on the target when both touch it: Spot's true speed
at that moment is kept, and the one of the closing that began the longest hold is the run's.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping

import numpy as np

from spotgrasp.sim.client import Sim
from spotgrasp.verdict import LIFT_SUCCESS, Verdict


class WorldJudge:
    """Ground truth beside the robot: the target's lift and hold, the others' displacement."""

    def __init__(
        self,
        sim: Sim,
        objects: dict[str, int],
        target: str,
        hand: tuple[int, frozenset[int]],
        *,
        fingers: frozenset[int],
        base_speed: Callable[[], float],
        carried: Mapping[str, Callable[[float], np.ndarray]] | None = None,
    ):
        """`objects`: name -> body; `hand`: the robot's body and its hand's links, `fingers`
        the two finger links among them; `base_speed`: Spot's true speed now (m/s); `carried`:
        how far the scene's motion has carried each moving object by a time."""
        self.sim = sim
        client = sim.client
        self.objects = objects
        self.target = target
        self.hand = hand
        self.frames = {  # name -> its own frame in pybullet's centre-of-mass frame
            name: client.invertTransform(*client.getDynamicsInfo(body, -1)[3:5])
            for name, body in objects.items()
        }
        self.rest_z = self._lowest_point()
        self.others = {name: self._position(name) for name in objects if name != target}
        self.lift = 0.0  # the highest lift so far
        self.lift_now = 0.0
        self.held_since: float | None = None
        self.held_s = 0.0
        self.moved = dict.fromkeys(self.others, 0.0)
        self.carried = carried or {}
        self.fingers = fingers
        self.base_speed = base_speed
        self.closed = False  # both fingers on the target now
        self.closed_at_speed: float | None = None  # Spot's speed when they last closed on it
        self.hold_closed_at_speed: float | None = None  # ... for the hold now, if held
        self.longest_hold_closed_at_speed: float | None = None  # ... for the longest hold

    def observe(self) -> None:
        """Call after every physics step."""
        robot, links = self.hand
        touching = [
            c[4] if c[2] == robot else None
            for c in self.sim.client.getContactPoints(bodyA=self.objects[self.target])
        ]
        closed = self.fingers <= set(touching)
        if closed and not self.closed:
            self.closed_at_speed = self.base_speed()
        self.closed = closed
        lift = self.lift_now = self._lowest_point() - self.rest_z
        self.lift = max(self.lift, lift)
        if lift >= LIFT_SUCCESS and all(link in links for link in touching):
            if self.held_since is None:
                self.held_since, self.hold_closed_at_speed = self.sim.time, self.closed_at_speed
            if self.sim.time - self.held_since > self.held_s:
                self.held_s = self.sim.time - self.held_since
                self.longest_hold_closed_at_speed = self.hold_closed_at_speed
        else:
            self.held_since = None
        for name, start in self.others.items():
            carried = self.carried[name](self.sim.time) if name in self.carried else 0.0
            moved = math.dist(self._position(name), np.add(start, carried))
            self.moved[name] = max(self.moved[name], moved)

    def verdict(self) -> Verdict:
        return Verdict(
            self.lift,
            self.held_s,
            self.held_since is not None,
            dict(self.moved),
            self.longest_hold_closed_at_speed,
        )

    def _position(self, name: str) -> tuple[float, float, float]:
        """Where `name`'s own frame is (objects.py's `body_pose`), in pybullet's own arithmetic:
        a `Pose` costs a third of a physics step."""
        client, body = self.sim.client, self.objects[name]
        position, quaternion = client.getBasePositionAndOrientation(body)
        return client.multiplyTransforms(position, quaternion, *self.frames[name])[0]

    def _lowest_point(self) -> float:
        return float(self.sim.client.getAABB(self.objects[self.target])[0][2])
