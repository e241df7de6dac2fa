"""Grasp candidates: the report's spherical generator and a pose-aware one from depth points.

Both return tool-frame poses in odom (approach along tool +z, fingers closing along tool x) with
a pre-grasp backed off along the approach. The pose-aware generator estimates the object's
footprint and yaw from its depth points and closes across the narrow side at the top (for the
bear: the head, front to back, where the plush is ~0.09 m deep, FACTS §3), top-down or tilted
about the closing axis to reach further. The closing axis comes from the one view that shows the
top part most elongated: each camera's view is registered to the others only to a cm or two,
and stacking them blurs a 0.136 x 0.094 m head into a round blob whose axis is noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from spotgrasp.geometry import Pose

PRE_GRASP = 0.15  # m back along the approach (the report's pre-grasp, FACTS §5)
SPHERICAL_STEP = np.radians(10.0)  # the report's yaw and pitch step (FACTS §5)
SPHERICAL_MIN_ELEVATION = np.radians(20.0)  # lower approaches put the wrist into the floor
# Tool frame this far below the object's top: the pads (0.065 m long, ending 0.015 m past the
# tool frame, URDF) then cover the top 2-8.5 cm, the head. 0.06-0.085 lifted the bear in every
# trial of bench/results/grasp_physics.md; 0.03-0.05 pinched only the crown and slipped.
GRASP_DEPTH = 0.07
TOP_BAND = 0.10  # m: points this close to the top describe the part grasped (the head)
TILTS = np.radians([0.0, 25.0, 45.0])  # tilt of the approach from vertical, about the closing axis
MIN_POINTS = 10
# Elongation (lambda1 - lambda2) / (lambda1 + lambda2) of a view's top band below which that view
# says nothing about the axis; the head seen whole from above is 0.35, a blurred blob < 0.15.
ELONGATED = 0.3


@dataclass(frozen=True)
class ObjectEstimate:
    """What perception believes about the target, in odom: centre, its covariance, and the
    foreground depth points of each view (camera) that sees it."""

    position: np.ndarray  # 3
    covariance: np.ndarray  # 3x3
    views: tuple[np.ndarray, ...]  # each N x 3

    @property
    def points(self) -> np.ndarray:
        return np.vstack(self.views) if self.views else np.zeros((0, 3))

    def merged(self, other: ObjectEstimate) -> ObjectEstimate:
        """Both estimates of one object: the information-weighted centre and every view, so a
        view that sees only part of it (too close, or from one side) cannot shrink its shape."""
        info_a, info_b = np.linalg.inv(self.covariance), np.linalg.inv(other.covariance)
        covariance = np.linalg.inv(info_a + info_b)
        position = covariance @ (info_a @ self.position + info_b @ other.position)
        return ObjectEstimate(position, covariance, self.views + other.views)


@dataclass(frozen=True)
class Footprint:
    """An oriented box fitted to the points: centre, half sizes (long, short, height), yaw."""

    centre: np.ndarray
    half_extents: np.ndarray
    yaw: float  # of the long side
    top: float


@dataclass(frozen=True)
class GraspCandidate:
    pose: Pose  # tool frame at the grasp, odom
    generator: str
    label: str
    tilt: float = 0.0  # rad from vertical

    @property
    def pre_grasp(self) -> Pose:
        return self.pose @ Pose((0.0, 0.0, -PRE_GRASP), (0.0, 0.0, 0.0, 1.0))


def footprint(points: np.ndarray) -> Footprint:
    """Principal axes of the points' floor projection; a 2.5-97.5% span ignores depth outliers."""
    xy = points[:, :2]
    centre_xy = np.median(xy, axis=0)
    yaw, _ = _axis(points)
    rotation = np.array([[np.cos(yaw), np.sin(yaw)], [-np.sin(yaw), np.cos(yaw)]])
    local = (xy - centre_xy) @ rotation.T
    low, high = np.percentile(local, [2.5, 97.5], axis=0)
    mid = (low + high) / 2.0
    centre_xy = centre_xy + rotation.T @ mid
    top = float(np.percentile(points[:, 2], 99.0))
    half = np.array([(high[0] - low[0]) / 2, (high[1] - low[1]) / 2, top / 2])
    return Footprint(np.array([*centre_xy, top / 2]), half, yaw, top)


def _axis(points: np.ndarray) -> tuple[float, float]:
    """The yaw of the points' long floor axis and how elongated they are (0 round, 1 a line)."""
    xy = points[:, :2] - np.median(points[:, :2], axis=0)
    values, vectors = np.linalg.eigh(np.cov(xy.T))
    elongation = float((values[1] - values[0]) / max(values[1] + values[0], 1e-12))
    return float(np.arctan2(vectors[1, 1], vectors[0, 1])), elongation


def object_top(estimate: ObjectEstimate) -> float:
    """The object's top: twice its centre's height, as it rests on the odom floor (z = 0, DESIGN
    §3.2). The centre is fused over every frame; the points' top is not: it comes from each
    camera's latest view only, where holes at grazing angles thin the top, and closing 1 cm too
    low put the pads on the head's lower edge (bench scenes 54 and 64 closed on nothing)."""
    return 2.0 * float(estimate.position[2])


def top_part_yaw(estimate: ObjectEstimate) -> float:
    """The long axis of the object's top part (within TOP_BAND of its top): from the view that
    shows it most elongated, or from all views' points together when none shows it elongated
    enough."""
    whole = footprint(estimate.points)
    bands = [v[v[:, 2] > whole.top - TOP_BAND] for v in estimate.views]
    bands = [b for b in bands if len(b) >= MIN_POINTS]
    if not bands:
        return whole.yaw
    yaw, elongation = max((_axis(b) for b in bands), key=lambda axis: axis[1])
    return yaw if elongation >= ELONGATED else _axis(np.vstack(bands))[0]


def _tool_pose(position: np.ndarray, approach: np.ndarray, closing: np.ndarray) -> Pose:
    z = approach / np.linalg.norm(approach)
    x = closing - closing.dot(z) * z
    x /= np.linalg.norm(x)
    return Pose.from_matrix(_matrix(np.column_stack([x, np.cross(z, x), z]), position))


def _matrix(rotation: np.ndarray, position: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = rotation, position
    return out


def pose_aware_candidates(estimate: ObjectEstimate, robot_xy: np.ndarray) -> list[GraspCandidate]:
    """Close across the narrow side of the top part, top-down first, then tilted towards the
    side away from the robot (the tilt moves the wrist back towards Spot: more reach)."""
    if len(estimate.points) < MIN_POINTS:
        return []
    yaw = top_part_yaw(estimate)
    closing = np.array([-np.sin(yaw), np.cos(yaw), 0.0])  # the short side
    grasp = np.array([*estimate.position[:2], object_top(estimate) - GRASP_DEPTH])
    away = grasp[:2] - robot_xy
    away = away / max(np.linalg.norm(away), 1e-9)
    out = []
    for tilt in TILTS:
        sides = (1.0,) if tilt == 0.0 else (1.0, -1.0)
        lean = np.cross([0.0, 0.0, 1.0], closing)  # horizontal, normal to the closing axis
        lean = lean if lean[:2] @ away >= 0 else -lean
        for side in sides:
            approach = np.cos(tilt) * np.array([0.0, 0.0, -1.0]) + np.sin(tilt) * side * lean
            for sign in (1.0, -1.0):  # the gripper is symmetric: both wrist turns
                label = f"narrow side, tilt {np.degrees(tilt):.0f} deg" + (
                    "" if side > 0 else " (leaning back)"
                )
                out.append(
                    GraspCandidate(
                        _tool_pose(grasp, approach, sign * closing),
                        "pose_aware",
                        label,
                        float(tilt),
                    )
                )
    return out


def spherical_candidates(estimate: ObjectEstimate, robot_xy: np.ndarray) -> list[GraspCandidate]:
    """The report's generator: approaches from a sphere around the object point, yaw and pitch
    stepped by 10 deg, nearest to top-down and to the robot's bearing first; the fingers close
    horizontally whatever the object's shape."""
    centre = np.asarray(estimate.position, dtype=float)
    bearing = float(np.arctan2(*(centre[:2] - robot_xy)[::-1]))
    out = []
    elevations = np.arange(np.pi / 2, SPHERICAL_MIN_ELEVATION - 1e-9, -SPHERICAL_STEP)
    yaws = np.arange(0.0, 2 * np.pi, SPHERICAL_STEP)
    yaws = sorted(yaws, key=lambda y: abs(np.angle(np.exp(1j * (y - bearing)))))
    for elevation in elevations:
        for yaw in yaws if elevation < np.pi / 2 - 1e-9 else yaws[:18]:
            horizontal = np.array([np.cos(yaw), np.sin(yaw), 0.0])
            approach = np.cos(elevation) * horizontal - np.sin(elevation) * np.array([0, 0, 1.0])
            closing = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
            label = f"elevation {np.degrees(elevation):.0f} deg, yaw {np.degrees(yaw):.0f} deg"
            out.append(
                GraspCandidate(
                    _tool_pose(centre, approach, closing),
                    "spherical",
                    label,
                    float(np.pi / 2 - elevation),
                )
            )
    return out


GENERATORS = {"pose_aware": pose_aware_candidates, "spherical": spherical_candidates}
