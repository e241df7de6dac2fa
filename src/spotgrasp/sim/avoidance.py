"""Spot's own obstacle avoidance, as the black box does it: the body keeps a padding from the
objects it has been told of (what its cameras perceive: tasks fuse them, never the true world),
by turning its velocity onto the tangent of each object's keep-out circle. Pure numpy.

Spot's footprint is a capsule: a segment along the body's x axis, BODY_HALF_WIDTH round it,
BODY_HALF_LENGTH from the centre to either end. The legs stand within it (docs/robot.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from spotgrasp.geometry import SE2

# Spot's footprint from its centre (FACTS §2): the hull's nose at 0.445 m, the legs 0.5 m wide
BODY_HALF_LENGTH, BODY_HALF_WIDTH = 0.445, 0.25
# m Spot keeps from an object's keep-out circle: an estimate of the padding the real robot's
# obstacle avoidance keeps (its SDK's mobility parameters set one; no figure in FACTS), which
# also covers the legs' swing beyond the body's outline.
PADDING = 0.1
LOOK_AHEAD = 1.0  # m beyond the padding within which Spot starts to steer round an object


@dataclass(frozen=True)
class Keepout:
    """A perceived object as the avoidance holds it: a circle on the floor (odom)."""

    x: float
    y: float
    radius: float


def nearest_on_body(pose: SE2, x: float, y: float) -> np.ndarray:
    """The point of the footprint capsule's axis nearest (x, y), in odom."""
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    half = BODY_HALF_LENGTH - BODY_HALF_WIDTH
    along = (x - pose.x) * c + (y - pose.y) * s
    along = min(max(along, -half), half)
    return np.array([pose.x + along * c, pose.y + along * s])


def clearance(pose: SE2, keepout: Keepout) -> float:
    """How far Spot's footprint, standing at `pose`, is from the keep-out circle (< 0: inside)."""
    axis = nearest_on_body(pose, keepout.x, keepout.y)
    gap = math.hypot(keepout.x - axis[0], keepout.y - axis[1])
    return gap - BODY_HALF_WIDTH - keepout.radius


def footprint_clear(pose: SE2, keepouts: Sequence[Keepout], margin: float = PADDING) -> bool:
    """Spot standing at `pose` keeps `margin` from every keep-out circle."""
    return all(clearance(pose, k) >= margin for k in keepouts)


def steer(pose: SE2, velocity: np.ndarray, keepouts: Sequence[Keepout]) -> np.ndarray:
    """The body-frame velocity (forward, left, yaw rate) turned round the objects ahead: where
    the footprint, going straight on, would pass within PADDING of a keep-out circle, its
    direction is turned onto the tangent of that circle grown by the padding and Spot's
    half-width, at the same speed; inside it, the part towards the object is dropped."""
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    odom = np.array([c * velocity[0] - s * velocity[1], s * velocity[0] + c * velocity[1]])
    for keepout in keepouts:
        odom = _round(pose, odom, keepout)
    forward, left = c * odom[0] + s * odom[1], -s * odom[0] + c * odom[1]
    return np.array([forward, left, velocity[2]])


def _round(pose: SE2, odom: np.ndarray, keepout: Keepout) -> np.ndarray:
    speed = float(np.hypot(*odom))
    if speed < 1e-9:
        return odom
    centre = np.array([keepout.x, keepout.y])
    axis = nearest_on_body(pose, keepout.x, keepout.y)
    to_centre = centre - axis
    distance = float(np.hypot(*to_centre))
    keep = keepout.radius + BODY_HALF_WIDTH + PADDING
    towards = float(odom @ to_centre) / max(distance, 1e-9)
    if towards <= 0.0 or distance > keep + LOOK_AHEAD:
        return odom  # going away from it, or far from it
    if distance <= keep:  # inside the padding: slide along it, never nearer
        return odom - towards * to_centre / max(distance, 1e-9)
    direction = odom / speed
    passing = abs(direction[0] * to_centre[1] - direction[1] * to_centre[0])
    if passing >= keep:
        return odom  # straight on passes clear
    half_angle = math.asin(keep / distance)
    base = math.atan2(to_centre[1], to_centre[0])
    tangents = [base + half_angle, base - half_angle]
    best = max(tangents, key=lambda a: math.cos(a) * direction[0] + math.sin(a) * direction[1])
    return speed * np.array([math.cos(best), math.sin(best)])
