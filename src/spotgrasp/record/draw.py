"""How the recording draws things: shapes, colours, sizes, and the archetypes they make.

Only the recorder uses this module; it says where and when, this says how it looks.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import rerun as rr
from scipy.spatial.transform import Rotation

from spotgrasp.geometry import Intrinsics, Pose

FRUSTUM_DISTANCE_M = 0.15  # drawn image-plane distance: small beside a 1.1 m robot
PRE_GRASP_M = 0.15  # approach arrow length = the report's pre-grasp offset (FACTS.md §5)
GOAL_ARROW_M = 0.5  # base goal heading arrow: half Spot's body length, visible from 5 m
ACCEPTED_RGB, REJECTED_RGB = (40, 200, 40), (220, 40, 40)  # a measurement fused or gated out
ESTIMATE_RGB = (255, 140, 0)  # orange: stands out on the grey floor and the brown bear
GOAL_RGB, GRASP_RGB, PATH_RGB = (30, 120, 255), (230, 30, 200), (255, 220, 0)
TRAIL_RGB = {"base": GOAL_RGB, "tool": GRASP_RGB}  # where each has been, in its colour
# Box colours per detected class, in order of first appearance (Rerun's default palette is per
# entity, so every class would share one colour); saturated and dark enough that their labels
# read on a bright floor (yellow and light green did not).
BOX_PALETTE = ((235, 110, 0), (0, 130, 230), (220, 40, 40), (30, 150, 60), (150, 70, 220))
# Plot lines in order of first appearance within a panel (Rerun would shade one hue per panel).
SERIES_PALETTE = ((230, 60, 60), (40, 120, 230), (40, 170, 60), (230, 150, 0), (150, 60, 200))

SAME_OBJECT_OVERLAP = 0.5  # of the smaller box: two boxes are one object (distinct_boxes)

SIZE_LENGTHS = {"box": 3, "sphere": 1, "cylinder": 2, "capsule": 2, "mesh": 3}


@dataclass(frozen=True)
class Shape:
    """One piece of visual geometry of a link or object, in that body's frame.

    size: half-extents (box), (radius,) (sphere), (radius, length) (cylinder/capsule, along local
    z, centred on local_pose), scale xyz (mesh). color: rgba in 0-1.
    """

    kind: Literal["box", "sphere", "cylinder", "capsule", "mesh"]
    size: tuple[float, ...]
    local_pose: Pose
    color: tuple[float, float, float, float] = (0.7, 0.7, 0.7, 1.0)
    mesh_path: str | None = None

    def __post_init__(self) -> None:
        if len(self.size) != (n := SIZE_LENGTHS[self.kind]):
            raise ValueError(f"a {self.kind} size has {n} numbers, not {self.size}")
        if (self.kind == "mesh") != (self.mesh_path is not None):
            raise ValueError("mesh_path is given for, and only for, a mesh shape")


def transform(pose: Pose, **kwargs: object) -> rr.Transform3D:
    return rr.Transform3D(translation=pose.position, quaternion=pose.quaternion, **kwargs)


def pinhole(intrinsics: Intrinsics, **kwargs: object) -> rr.Pinhole:
    return rr.Pinhole(
        image_from_camera=intrinsics.matrix,
        resolution=[intrinsics.width, intrinsics.height],
        camera_xyz=rr.ViewCoordinates.RDF,  # optical frame: x right, y down, z forward
        image_plane_distance=FRUSTUM_DISTANCE_M,
        **kwargs,
    )


def primitives(shapes: Sequence[Shape]) -> rr.AsComponents:
    """One batched archetype for shapes of one primitive kind, placed by their local poses."""
    kind = shapes[0].kind
    centres = np.array([s.local_pose.position for s in shapes])
    quats = np.array([s.local_pose.quaternion for s in shapes])
    style = {"quaternions": quats, "colors": [s.color for s in shapes], "fill_mode": "solid"}
    sizes = np.array([s.size for s in shapes], dtype=float)
    if kind == "box":
        return rr.Boxes3D(half_sizes=sizes, centers=centres, **style)
    if kind == "sphere":
        return rr.Ellipsoids3D(radii=sizes[:, 0], centers=centres, **style)
    radii, lengths = sizes[:, 0], sizes[:, 1]
    if kind == "cylinder":
        return rr.Cylinders3D(radii=radii, lengths=lengths, centers=centres, **style)
    # Rerun's capsule starts at its translation and runs along +z; ours is centred.
    starts = centres - Rotation.from_quat(quats).apply([0.0, 0.0, 1.0]) * lengths[:, None] / 2
    return rr.Capsules3D(radii=radii, lengths=lengths, translations=starts, **style)


def estimate(
    position: np.ndarray, covariance: np.ndarray | None, age: float
) -> tuple[rr.Points3D, rr.Ellipsoids3D]:
    """An estimated position (its age, s, in its label) and its 2-sigma ellipsoid, if known."""
    label = f"estimate, {age:.1f} s old"
    point = rr.Points3D([position], radii=0.025, colors=[ESTIMATE_RGB], labels=[label])
    if covariance is None:
        return point, rr.Ellipsoids3D.cleared()
    variances, axes = np.linalg.eigh(covariance)
    if np.linalg.det(axes) < 0:
        axes[:, 0] = -axes[:, 0]  # a proper rotation
    ellipsoid = rr.Ellipsoids3D(
        half_sizes=[2.0 * np.sqrt(np.clip(variances, 0.0, None))],  # 2 sigma
        centers=[position],
        quaternions=[Rotation.from_matrix(axes).as_quat()],
        colors=[ESTIMATE_RGB],
        line_radii=0.004,
    )
    return point, ellipsoid


def goal_arrow() -> rr.Arrows3D:
    """The base goal's heading, along its frame's +x."""
    return rr.Arrows3D(
        origins=[[0.0, 0.0, 0.0]],
        vectors=[[GOAL_ARROW_M, 0.0, 0.0]],
        colors=[GOAL_RGB],
        radii=0.015,
        labels=["base goal"],
    )


def approach_arrow() -> rr.Arrows3D:
    """A grasp's approach along the tool's +z, from the pre-grasp offset to the grasp."""
    return rr.Arrows3D(
        origins=[[0.0, 0.0, -PRE_GRASP_M]],
        vectors=[[0.0, 0.0, PRE_GRASP_M]],
        colors=[GRASP_RGB],
        radii=0.008,
    )


def turn_boxes(boxes_xyxy: np.ndarray, turns: int, width: int, height: int) -> np.ndarray:
    """Boxes in an image of `width` x `height` pixels, as they lie in `np.rot90(image, turns)`:
    each counter-clockwise quarter turn takes (u, v) to (v, width - u)."""
    boxes = np.asarray(boxes_xyxy, dtype=float).reshape(-1, 4)
    corners = boxes.reshape(-1, 2, 2)  # (u0, v0), (u1, v1)
    for _ in range(turns % 4):
        corners = np.stack([corners[..., 1], width - corners[..., 0]], axis=-1)
        width, height = height, width
    return np.concatenate([corners.min(axis=1), corners.max(axis=1)], axis=1)


def distinct_boxes(boxes_xyxy: np.ndarray, scores: Sequence[float]) -> list[int]:
    """Indices of the boxes to draw, best first: one per object. The detector suppresses
    overlaps within a class only, so one object can carry a box per class it resembles, and a
    part of it (a bear's head) a second box of its class; a box that lies more than
    SAME_OBJECT_OVERLAP inside a better one, or a better one inside it, is that object again."""
    boxes = np.asarray(boxes_xyxy, dtype=float).reshape(-1, 4)
    areas = np.prod(np.clip(boxes[:, 2:] - boxes[:, :2], 0.0, None), axis=1)
    kept: list[int] = []
    for i in np.argsort(-np.asarray(scores, dtype=float), kind="stable"):
        low = np.maximum(boxes[kept, :2], boxes[i, :2])
        high = np.minimum(boxes[kept, 2:], boxes[i, 2:])
        overlap = np.prod(np.clip(high - low, 0.0, None), axis=1)
        smaller = np.minimum(areas[kept], areas[i])
        if not np.any(overlap > SAME_OBJECT_OVERLAP * np.maximum(smaller, 1e-9)):
            kept.append(int(i))
    return kept


def table(title: str, rows: Mapping[str, object]) -> rr.TextDocument:
    body = "\n".join(f"| {key} | {value} |" for key, value in rows.items())
    return rr.TextDocument(f"| {title} | |\n|---|---|\n{body}\n", media_type="text/markdown")
