"""The visual geometry of pybullet bodies, as recorder `Shape`s in each link's own frame."""

from __future__ import annotations

from pathlib import Path

import pybullet
import pybullet_data
from pybullet_utils.bullet_client import BulletClient

from spotgrasp.geometry import Pose
from spotgrasp.record import Shape


def visual_shapes(client: BulletClient, body: int) -> dict[int, list[Shape]]:
    """Shapes per link index (-1 = base) in the link's URDF frame."""
    shapes: dict[int, list[Shape]] = {}
    for data in client.getVisualShapeData(body):
        link, kind, dims, mesh = data[1], data[2], data[3], data[4]
        local = Pose(data[5], data[6])
        color = tuple(float(c) for c in data[7])
        shape = _shape(kind, dims, _resolve(mesh.decode()), local, color)
        if shape is not None:
            shapes.setdefault(link, []).append(shape)
    return shapes


def _shape(kind: int, dims: tuple, mesh: str, local: Pose, color: tuple) -> Shape | None:
    if kind == pybullet.GEOM_BOX:
        return Shape("box", tuple(d / 2.0 for d in dims), local, color)
    if kind == pybullet.GEOM_SPHERE:
        return Shape("sphere", (dims[0],), local, color)
    if kind in (pybullet.GEOM_CYLINDER, pybullet.GEOM_CAPSULE):
        name = "cylinder" if kind == pybullet.GEOM_CYLINDER else "capsule"
        return Shape(name, (dims[1], dims[0]), local, color)
    if kind == pybullet.GEOM_MESH and mesh:
        return Shape("mesh", tuple(dims[:3]), local, color, mesh_path=mesh)
    return None  # planes and heightfields are not drawn


def _resolve(mesh: str) -> str:
    """pybullet reports meshes as given, often relative to pybullet_data."""
    if not mesh or Path(mesh).is_absolute():
        return mesh
    return str(Path(pybullet_data.getDataPath()) / mesh)
