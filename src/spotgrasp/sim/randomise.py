"""Domain randomisation for synthetic detector datasets: clutter, floor looks, teleported poses
and image-only renders with segmentation.

Only dataset generation uses this module: it moves things by hand (no physics) and reads ground
truth (segmentation, bounding boxes), which a run must never do.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pybullet_data

from spotgrasp.config import LightConfig
from spotgrasp.geometry import Intrinsics, Pose
from spotgrasp.sim.cameras import CAMERAS, CameraName, render_image
from spotgrasp.sim.world import World

RANDOM_URDF_COUNT = 1000  # pybullet_data/random_urdfs/000..999 (FACTS.md §3)
FLOOR_CLEARANCE = 0.001  # m: as sim.objects, so nothing starts interpenetrating


def spawn_clutter(
    world: World, index: int, *, rgba: tuple[float, float, float, float], scale: float
) -> int:
    """One of pybullet_data's procedural shapes as unlabelled clutter; returns its body id."""
    name = f"{index % RANDOM_URDF_COUNT:03d}"
    path = Path(pybullet_data.getDataPath()) / "random_urdfs" / name / f"{name}.urdf"
    body = world.sim.client.loadURDF(str(path), globalScaling=scale)
    world.sim.client.changeVisualShape(body, -1, rgbaColor=rgba)
    return body


def place_on_floor(world: World, body: int, *, x: float, y: float, quaternion: np.ndarray) -> None:
    """Teleport a body to (x, y) with an orientation, resting its lowest point on the floor."""
    client = world.sim.client
    client.resetBasePositionAndOrientation(body, (x, y, 0.0), quaternion)
    lowest = client.getAABB(body)[0][2]
    client.resetBasePositionAndOrientation(body, (x, y, FLOOR_CLEARANCE - lowest), quaternion)


def box_corners(world: World, body: int) -> np.ndarray:
    """The 8 corners (8 x 3) of a body's world-axis-aligned bounding box."""
    low, high = (np.asarray(v) for v in world.sim.client.getAABB(body))
    grid = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], dtype=float)
    return low + grid * (high - low)


def paint_floor(world: World, *, texture: Path | None, rgb: tuple[float, float, float]) -> None:
    """Replace the floor's texture (an image file; None = plain) and tint."""
    world.paint_floor(texture, rgb)


def camera_pose(world: World, camera: CameraName) -> Pose:
    """The camera's optical frame in the odom frame, from the robot's current kinematics."""
    return world.robot.link_pose(CAMERAS[camera].image_link)


def render_labelled(
    world: World, camera: CameraName, light: LightConfig, *, lens: Intrinsics | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The camera's raw image (as `World.capture` gives it, at `lens`: default the sensor's)
    and its body-id segmentation, without the depth render that labelling does not need."""
    spec = CAMERAS[camera]
    shot = render_image(
        world.sim,
        spec,
        camera_pose(world, camera),
        light,
        lens=lens or spec.image,
        segmentation=True,
    )
    assert shot.segmentation is not None
    return shot.image, shot.segmentation
