"""Poses, frames and camera projection. Pure numpy/scipy, shared by every layer.

Conventions: quaternions are (x, y, z, w) as pybullet returns them; camera optical frames have
z out of the lens, x right, y down; pixel (u, v) has u to the right and v down.

`Pose` composes, inverts and applies with scipy's own quaternion formulas written out in plain
floats (`rotation_matrix`, `rotate`, ...): the same numbers as `Rotation`, float for float,
without its per-object validation, which cost a dynamic trial seconds (issue 25).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.spatial.transform import Rotation


@dataclass(frozen=True)
class Pose:
    """A rigid transform: the pose of a child frame expressed in a parent frame."""

    position: np.ndarray
    quaternion: np.ndarray  # x, y, z, w

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", np.asarray(self.position, dtype=float).reshape(3))
        quat = np.asarray(self.quaternion, dtype=float).reshape(4)
        object.__setattr__(self, "quaternion", quat / np.linalg.norm(quat))

    @classmethod
    def identity(cls) -> Pose:
        return cls(np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]))

    @classmethod
    def from_matrix(cls, matrix: np.ndarray) -> Pose:
        return cls(matrix[:3, 3], Rotation.from_matrix(matrix[:3, :3]).as_quat())

    @classmethod
    def from_xyz_rpy(cls, xyz: tuple[float, float, float], rpy: tuple[float, float, float]) -> Pose:
        """Fixed-axis roll, pitch, yaw as URDF writes them."""
        return cls(np.asarray(xyz), Rotation.from_euler("xyz", rpy).as_quat())

    @property
    def rotation(self) -> Rotation:
        return Rotation.from_quat(self.quaternion)

    @property
    def matrix(self) -> np.ndarray:
        out = np.eye(4)
        out[:3, :3] = rotation_matrix(_unit(self.quaternion))
        out[:3, 3] = self.position
        return out

    def __matmul__(self, other: Pose) -> Pose:
        unit = _unit(self.quaternion)
        return Pose(
            self.position + rotate(rotation_matrix(unit), other.position),
            _unit(_compose(unit, _unit(other.quaternion))),
        )

    def inverse(self) -> Pose:
        inverse = conjugate(_unit(self.quaternion))
        return Pose(-rotate(rotation_matrix(inverse), self.position), inverse)

    def apply(self, points: np.ndarray) -> np.ndarray:
        """Map points (N×3 or 3) from the child frame into the parent frame."""
        return rotate(rotation_matrix(_unit(self.quaternion)), points) + self.position


Quaternion = tuple[float, float, float, float]  # x, y, z, w


def _unit(quaternion: np.ndarray | Quaternion) -> Quaternion:
    """The quaternion scaled to unit norm as `Rotation.from_quat` does (its sum order)."""
    x, y, z, w = (float(value) for value in quaternion)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    return x / norm, y / norm, z / norm, w / norm


def _compose(p: Quaternion, q: Quaternion) -> Quaternion:
    """The rotation p after q (Hamilton product), as `Rotation.__mul__` computes it."""
    px, py, pz, pw = p
    qx, qy, qz, qw = q
    return (
        pw * qx + qw * px + (py * qz - pz * qy),
        pw * qy + qw * py + (pz * qx - px * qz),
        pw * qz + qw * pz + (px * qy - py * qx),
        pw * qw - px * qx - py * qy - pz * qz,
    )


def conjugate(q: Quaternion) -> Quaternion:
    """The inverse turn of a unit quaternion, as `Rotation.inv` writes it."""
    x, y, z, w = q
    return -x, -y, -z, w


def yaw_quaternion(yaw: float) -> Quaternion:
    """A turn about z, as `Rotation.from_euler("z", yaw)` writes it."""
    return 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)


def rotation_matrix(q: Quaternion) -> np.ndarray:
    """The 3x3 matrix of a unit quaternion, as `Rotation.as_matrix` computes it."""
    x, y, z, w = q
    x2, y2, z2, w2 = x * x, y * y, z * z, w * w
    xy, zw, xz, yw, yz, xw = x * y, z * w, x * z, y * w, y * z, x * w
    return np.array(
        [
            [x2 - y2 - z2 + w2, 2 * (xy - zw), 2 * (xz + yw)],
            [2 * (xy + zw), -x2 + y2 - z2 + w2, 2 * (yz - xw)],
            [2 * (xz - yw), 2 * (yz + xw), -x2 - y2 + z2 + w2],
        ]
    )


def rotate(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (N x 3 or 3) turned by a `rotation_matrix`, multiplied as `Rotation.apply` does."""
    points = np.asarray(points, dtype=float)
    matrix = matrix[None]
    if points.ndim == 1:
        return np.matmul(matrix, points)[0]
    if len(points) == 1:
        return np.matmul(matrix, points[0])
    return np.matmul(matrix, points, axes=[(-2, -1), (-1, -2), (-1, -2)])[0]


@dataclass(frozen=True)
class SE2:
    """A planar pose: Spot's body on the floor, in the odom frame."""

    x: float
    y: float
    yaw: float

    def to_pose(self, z: float = 0.0) -> Pose:
        return Pose((self.x, self.y, z), yaw_quaternion(self.yaw))

    def relative_to(self, frame: SE2) -> SE2:
        """This pose expressed in another planar frame."""
        c, s = np.cos(frame.yaw), np.sin(frame.yaw)
        dx, dy = self.x - frame.x, self.y - frame.y
        return SE2(c * dx + s * dy, -s * dx + c * dy, wrap_angle(self.yaw - frame.yaw))

    def compose(self, local: SE2) -> SE2:
        """Apply a displacement given in this pose's own frame."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        return SE2(
            self.x + c * local.x - s * local.y,
            self.y + s * local.x + c * local.y,
            wrap_angle(self.yaw + local.yaw),
        )


def wrap_angle(angle: float) -> float:
    """Angle in [-pi, pi)."""
    return float((angle + np.pi) % (2 * np.pi) - np.pi)


LensModel = Literal["pinhole", "equidistant"]


def segment_distance(point: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """How near `point` comes to the segment from `a` to `b` (m)."""
    ab = b - a
    along = float(np.clip((point - a) @ ab / max(float(ab @ ab), 1e-12), 0.0, 1.0))
    return float(np.linalg.norm(point - (a + along * ab)))


@dataclass(frozen=True)
class Intrinsics:
    """A camera's lens: focal lengths and principal point in pixels, image size, and model.

    `pinhole`: u = fx x/z + cx. `equidistant` (fisheye): the radius from the principal point is
    f * theta, theta being the angle between the ray and the optical axis (as cv2.fisheye with
    zero distortion coefficients).
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    model: LensModel = "pinhole"

    @classmethod
    def centred(cls, width: int, height: int, focal: float) -> Intrinsics:
        return cls(width, height, focal, focal, width / 2.0, height / 2.0)

    def scaled(self, scale: float) -> Intrinsics:
        """The same lens on an image resized by `scale` (pixel centres at index + 0.5)."""
        return Intrinsics(
            round(self.width * scale),
            round(self.height * scale),
            self.fx * scale,
            self.fy * scale,
            self.cx * scale,
            self.cy * scale,
            self.model,
        )

    @property
    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def project(self, points_camera: np.ndarray) -> np.ndarray:
        """Optical-frame points (N x 3, z > 0) to pixel coordinates (N x 2)."""
        pts = np.atleast_2d(np.asarray(points_camera, dtype=float))
        if self.model == "pinhole":
            nx, ny = pts[:, 0] / pts[:, 2], pts[:, 1] / pts[:, 2]
        else:
            lateral = np.hypot(pts[:, 0], pts[:, 1])
            theta = np.arctan2(lateral, pts[:, 2])
            scale = np.divide(theta, lateral, out=np.zeros_like(theta), where=lateral > 0)
            nx, ny = pts[:, 0] * scale, pts[:, 1] * scale
        return np.stack([self.fx * nx + self.cx, self.fy * ny + self.cy], axis=1)

    def rays(self, pixels: np.ndarray) -> np.ndarray:
        """Viewing rays (N x 3) through pixels, scaled to z = 1."""
        px = np.atleast_2d(np.asarray(pixels, dtype=float))
        nx, ny = (px[:, 0] - self.cx) / self.fx, (px[:, 1] - self.cy) / self.fy
        if self.model == "equidistant":
            theta = np.hypot(nx, ny)
            scale = np.divide(np.tan(theta), theta, out=np.ones_like(theta), where=theta > 0)
            nx, ny = nx * scale, ny * scale
        return np.stack([nx, ny, np.ones_like(nx)], axis=1)

    def back_project(self, pixels: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """Pixels (N x 2) with depth along the optical axis (N) to optical-frame points (N x 3)."""
        return self.rays(pixels) * np.asarray(depth, dtype=float).reshape(-1, 1)
