"""The object catalogue: what each scene class looks like and weighs, and how it is spawned.

Meshes come from pybullet_data (FACTS.md §3). Each body is made centred on its own bounding box and
upright, so that a scene's (x, y, yaw) means what a user expects; the z that rests it on the floor
is found from the shape itself.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pybullet
import pybullet_data
from pybullet_utils.bullet_client import BulletClient
from scipy.spatial.transform import Rotation

from spotgrasp.config import PhysicsConfig
from spotgrasp.geometry import Pose
from spotgrasp.sim.textures import textured_mesh

UPRIGHT_Y_UP = (np.pi / 2, 0.0, 0.0)  # the teddy and duck meshes are modelled Y-up
FLOOR_CLEARANCE = 0.001  # spawn this far above the floor so nothing starts interpenetrating
PYBULLET_ROLLING_FRICTION = 0.0  # what pybullet gives a new body (getDynamicsInfo)


@dataclass(frozen=True)
class ObjectModel:
    """A catalogue entry. `box_size` makes a primitive box; otherwise the meshes are used."""

    mass: float
    rgba: tuple[float, float, float, float]
    lateral_friction: float
    visual_mesh: str | None = None
    collision_mesh: str | None = None
    mesh_scale: float = 1.0
    upright_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    box_size: tuple[float, float, float] | None = None
    # centre of mass from the bounding-box centre, upright frame, m at scale 1
    com_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rolling_friction: float = 0.0005
    # Soft contact (N/m, N s/m) for plush objects; None keeps pybullet's rigid contacts.
    contact_stiffness: float | None = None
    contact_damping: float | None = None


@dataclass(frozen=True)
class Looks:
    """How one spawned object differs from its catalogue entry, so that datasets hold many
    bears and not one: an image on its visual mesh (None: the mesh's own look), a colour (None:
    the catalogue's; it tints the image) and a stretch of each upright axis on top of the
    scene's scale."""

    texture: Path | None = None
    rgba: tuple[float, float, float, float] | None = None
    stretch: tuple[float, float, float] = (1.0, 1.0, 1.0)


CATALOGUE_LOOKS = Looks()  # what a scene file's object looks like

CATALOGUE: dict[str, ObjectModel] = {
    # scale 3 gives the report's 0.23 x 0.19 x 0.28 m bear (FACTS §3); a plush weighs ~0.25 kg
    "teddy_bear": ObjectModel(
        mass=0.25,
        rgba=(0.55, 0.36, 0.2, 1.0),
        lateral_friction=1.2,
        visual_mesh="teddy2_VHACD_CHs.obj",
        collision_mesh="teddy2_VHACD_CHs.obj",
        mesh_scale=0.3,
        upright_rpy=UPRIGHT_Y_UP,
        # A plush sits: its stuffing settles into the seat and legs (centre of mass low and
        # towards the legs) and its cloth does not roll. With the rigid hulls' own uniform-density
        # centroid (0, 0.007, -0.027) and low rolling friction the mesh topples within 1 s.
        com_offset=(0.0, 0.03, -0.06),
        rolling_friction=0.03,
        # The plush gives: every part of the rigid mesh is wider than the 0.085 m stroke
        # (FACTS §3), and rigid hulls squeezed at 100 N pop out of the pads (1 lift in 4 trials).
        # At 3000-6000 N/m a 40 N grip sinks each pad ~1 cm into the head, as into stuffing, and
        # the 2.5 N bear sinks < 1 mm into the floor (3000 N/m sank it 0.8 mm, enough to shift
        # tests/test_cameras.py's depth check past its 4 mm). Damped ~4x critical for 0.25 kg:
        # stuffing does not bounce. Trials: bench/results/grasp_physics.md.
        contact_stiffness=4000.0,
        contact_damping=270.0,
    ),
    "duck": ObjectModel(
        mass=0.15,
        rgba=(1.0, 0.85, 0.1, 1.0),
        lateral_friction=1.0,
        visual_mesh="duck.obj",
        collision_mesh="duck_vhacd.obj",
        mesh_scale=0.08,
        upright_rpy=UPRIGHT_Y_UP,
    ),
    "mug": ObjectModel(
        mass=0.3,
        rgba=(0.85, 0.2, 0.2, 1.0),
        lateral_friction=1.0,
        visual_mesh="objects/mug.obj",
        collision_mesh="objects/mug_col.obj",
        mesh_scale=1.2,
    ),
    "box": ObjectModel(
        mass=0.3,
        rgba=(0.2, 0.4, 0.85, 1.0),
        lateral_friction=0.8,
        box_size=(0.16, 0.11, 0.09),
    ),
}


def object_model(object_class: str, physics: PhysicsConfig) -> ObjectModel:
    """The catalogue's model of a class, with the scene's physics estimates for the bear:
    its mass, and for `uniform` the centre of mass of its hulls at uniform density and
    pybullet's default rolling friction in place of the plush's."""
    model = CATALOGUE[object_class]
    if object_class != "teddy_bear":
        return model
    model = replace(model, mass=physics.bear_mass)
    if physics.bear_model == "plush":
        return model
    return replace(
        model,
        com_offset=tuple(_hull_centroid(model)),
        rolling_friction=PYBULLET_ROLLING_FRICTION,
    )


def spawn_object(
    client: BulletClient,
    object_class: str,
    *,
    x: float,
    y: float,
    yaw: float,
    scale: float,
    physics: PhysicsConfig,
    looks: Looks = CATALOGUE_LOOKS,
) -> int:
    """Create one catalogue object resting on the floor (z = 0), with the scene's physics
    estimates and `looks`; returns its body id."""
    model = object_model(object_class, physics)
    size = [scale * k for k in looks.stretch]  # per upright axis
    collision, visual = _shapes(client, model, size, looks)
    yaw_quat = Rotation.from_euler("z", yaw).as_quat()
    body = client.createMultiBody(
        baseMass=model.mass,
        baseCollisionShapeIndex=collision,
        baseVisualShapeIndex=visual,
        basePosition=(x, y, 0.0),
        baseOrientation=yaw_quat,
        baseInertialFramePosition=[c * k for c, k in zip(model.com_offset, size, strict=True)],
    )
    # pybullet resets and reports a body by its centre of mass: keep the link frame at (x, y)
    com_x, com_y, com_z = client.getBasePositionAndOrientation(body)[0]
    lowest = client.getAABB(body)[0][2]
    client.resetBasePositionAndOrientation(
        body, (com_x, com_y, com_z - lowest + FLOOR_CLEARANCE), yaw_quat
    )
    client.changeDynamics(
        body,
        -1,
        lateralFriction=model.lateral_friction,
        spinningFriction=0.01,
        rollingFriction=model.rolling_friction,
        restitution=0.0,
    )
    if model.contact_stiffness is not None:
        client.changeDynamics(
            body,
            -1,
            contactStiffness=model.contact_stiffness,
            contactDamping=model.contact_damping,
        )
    return body


def body_pose(client: BulletClient, body: int) -> Pose:
    """The body's own frame (its bounding-box centre), not pybullet's centre-of-mass frame."""
    position, quaternion = client.getBasePositionAndOrientation(body)
    inertial_position, inertial_orientation = client.getDynamicsInfo(body, -1)[3:5]
    return Pose(position, quaternion) @ Pose(inertial_position, inertial_orientation).inverse()


def _shapes(
    client: BulletClient, model: ObjectModel, size: list[float], looks: Looks
) -> tuple[int, int]:
    """Collision and visual shapes whose frame is the upright object's bounding-box centre,
    scaled `size` along its upright axes."""
    rgba = model.rgba if looks.rgba is None else looks.rgba
    if model.box_size is not None:
        if looks.texture is not None:
            raise ValueError("a primitive box names no texture")
        half = [s * k / 2.0 for s, k in zip(model.box_size, size, strict=True)]
        return (
            client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half),
            client.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=rgba),
        )
    upright = Rotation.from_euler("xyz", model.upright_rpy)
    # each mesh axis stretched as the upright axis it turns into (the catalogue turns by quarters)
    turned = np.abs(upright.as_matrix()).round().T @ size
    mesh_scale = [model.mesh_scale * k for k in turned]
    offset = -upright.apply(_mesh_centre(model.collision_mesh, mesh_scale))
    frame = {"collisionFramePosition": offset, "collisionFrameOrientation": upright.as_quat()}
    collision = client.createCollisionShape(
        pybullet.GEOM_MESH, fileName=model.collision_mesh, meshScale=mesh_scale, **frame
    )
    mesh = (
        model.visual_mesh
        if looks.texture is None
        else textured_mesh(model.visual_mesh, looks.texture)
    )
    visual = client.createVisualShape(
        pybullet.GEOM_MESH,
        fileName=str(mesh),
        meshScale=mesh_scale,
        rgbaColor=rgba,
        visualFramePosition=offset,
        visualFrameOrientation=upright.as_quat(),
    )
    return collision, visual


def surface_samples(
    object_class: str, count: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Points spread evenly over the upright object's surface at scale 1, and their unit normals,
    in its body frame (the bounding-box centre): the class's shape as a depth camera can see it."""
    model = CATALOGUE[object_class]
    if model.box_size is not None:
        half = np.asarray(model.box_size) / 2.0
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
        quads = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
        vertices = corners
        faces = np.array([[q[0], q[i], q[i + 1]] for q in quads for i in (1, 2)])
    else:
        vertices, faces = _read_obj(model.visual_mesh)
        scale = [model.mesh_scale] * 3
        centre = _mesh_centre(model.collision_mesh, scale)  # the body frame, as `_shapes` sets it
        upright = Rotation.from_euler("xyz", model.upright_rpy)
        vertices = upright.apply(vertices * model.mesh_scale - centre)
    triangles = vertices[faces]
    cross = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    area = np.linalg.norm(cross, axis=1)
    chosen = rng.choice(len(faces), count, p=area / area.sum())
    root, share = np.sqrt(rng.random(count)), rng.random(count)
    weights = np.stack([1 - root, root * (1 - share), root * share], axis=1)
    points = np.einsum("nk,nkd->nd", weights, triangles[chosen])
    return points, cross[chosen] / area[chosen, None]


def _read_obj(mesh: str) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles (0-based vertex indices) of a pybullet_data .obj mesh."""
    vertices, faces = [], []
    with (Path(pybullet_data.getDataPath()) / mesh).open() as lines:
        for line in lines:
            if line.startswith("v "):
                vertices.append(line.split()[1:4])
            elif line.startswith("f "):
                corners = [int(token.split("/")[0]) - 1 for token in line.split()[1:]]
                faces += [
                    [corners[0], corners[i], corners[i + 1]] for i in range(1, len(corners) - 1)
                ]
    return np.array(vertices, float), np.array(faces, int)


def _hull_centroid(model: ObjectModel) -> np.ndarray:
    """Centre of mass of the collision hulls at uniform density, from the bounding-box centre,
    upright frame, m at scale 1 (the frame of `ObjectModel.com_offset`): the sum of the signed
    tetrahedra each outward face spans with the origin."""
    vertices, faces = _read_obj(model.collision_mesh)
    triangles = vertices[faces] * model.mesh_scale
    volumes = np.einsum("ij,ij->i", triangles[:, 0], np.cross(triangles[:, 1], triangles[:, 2]))
    centroid = (triangles.sum(axis=1) / 4.0 * volumes[:, None]).sum(axis=0) / volumes.sum()
    centre = _mesh_centre(model.collision_mesh, [model.mesh_scale] * 3)
    return Rotation.from_euler("xyz", model.upright_rpy).apply(centroid - centre)


def _mesh_centre(mesh: str, mesh_scale: list[float]) -> np.ndarray:
    """Bounding-box centre of an .obj mesh in its own coordinates (the meshes are off-centre).

    Read from the file rather than from a probe body: pybullet's renderer keeps the visuals of a
    removed body and hands them to the next body that reuses its id.
    """
    vertices = _read_obj(mesh)[0]
    return (vertices.min(axis=0) + vertices.max(axis=0)) / 2.0 * np.asarray(mesh_scale)
