"""Domain randomisation for synthetic detector datasets: clutter, floor looks, object looks
(plush fur, colour and shape), teleported poses and image-only renders with segmentation.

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
from spotgrasp.sim.objects import Looks, spawn_object
from spotgrasp.sim.world import World

RANDOM_URDF_COUNT = 1000  # pybullet_data/random_urdfs/000..999 (FACTS.md §3)
FLOOR_CLEARANCE = 0.001  # m: as sim.objects, so nothing starts interpenetrating
# Plush fur (issue 34). The whole bear spans one image (sim/textures.py): FUR_SIZE texels over
# its 0.28 m, ~2 mm each, about one wrist-camera pixel at 2 m.
FUR_SIZE = 128
FUR_COLOURS: dict[str, tuple[int, int, int]] = {  # RGB of real plush
    "brown": (125, 84, 54),
    "dark_brown": (72, 49, 34),
    "honey": (188, 142, 88),
    "tan": (170, 136, 102),
    "cream": (222, 206, 176),
    "white": (226, 224, 216),
    "grey": (136, 134, 130),
    "black": (40, 37, 35),
    "pink": (222, 158, 174),
    "blue": (120, 152, 196),
}
P_ANY_FUR_COLOUR = 0.15  # furs of any colour instead, each channel in ANY_FUR_CHANNEL
ANY_FUR_CHANNEL = (30.0, 220.0)
FUR_BRIGHTNESS = (0.85, 1.1)  # the colour's scale
# the light over a fur: 1 plus each field (standard deviation 1) times its contrast
CLUMP_CONTRAST, FIBRE_CONTRAST, STRIPE_CONTRAST = 0.08, 0.12, 0.02
CLUMP_BAND = (0.08, 0.3)  # cycles per texel: tufts of 3-12 texels, 1-3 cm
# spectral widths (cycles per texel) along the fibres' lie and across it: streaks ~5 texels
# (1 cm) long and 1 wide; the bear's faces each take the image turned its own way
FIBRE_LENGTH, FIBRE_WIDTH = 0.08, 0.4
STRIPES = (8, 17)  # across the image (2-3.5 cm apart): pile brushed one way
FIBRE_TIPS = 0.12  # fibre tips lighter: towards white this much a deviation above 1
# a fur's look on a bear: a grey tint (BEAR_TINT) with each channel a little off it (TINT_HUE),
# and each upright axis stretched by BEAR_STRETCH, so one mesh makes many bears
BEAR_TINT = (0.75, 1.0)
TINT_HUE = (0.94, 1.0)
BEAR_STRETCH = (0.85, 1.15)


def spawn_clutter(
    world: World, index: int, *, rgba: tuple[float, float, float, float], scale: float
) -> int:
    """One of pybullet_data's procedural shapes as unlabelled clutter; returns its body id."""
    name = f"{index % RANDOM_URDF_COUNT:03d}"
    path = Path(pybullet_data.getDataPath()) / "random_urdfs" / name / f"{name}.urdf"
    body = world.sim.client.loadURDF(str(path), globalScaling=scale)
    world.sim.client.changeVisualShape(body, -1, rgbaColor=rgba)
    return body


def fur_image(rng: np.random.Generator, size: int = FUR_SIZE) -> np.ndarray:
    """A plush fur (size x size RGB, uint8): one plush colour lit by clumps, fibres and faint
    stripes. Periodic, as each noise is drawn in Fourier space."""
    if rng.random() < P_ANY_FUR_COLOUR:
        colour = rng.uniform(*ANY_FUR_CHANNEL, 3)
    else:
        colour = np.array(list(FUR_COLOURS.values())[int(rng.integers(len(FUR_COLOURS)))], float)
    colour = colour * rng.uniform(*FUR_BRIGHTNESS)
    fy, fx = np.meshgrid(np.fft.fftfreq(size), np.fft.rfftfreq(size), indexing="ij")
    lie = rng.uniform(0.0, np.pi)
    along = fx * np.cos(lie) + fy * np.sin(lie)
    across = fy * np.cos(lie) - fx * np.sin(lie)
    radius = np.hypot(fx, fy) + 1.0 / size
    clumps = _noise(rng, radius**-1.5 * ((radius > CLUMP_BAND[0]) & (radius < CLUMP_BAND[1])))
    fibres = _noise(rng, np.exp(-((along / FIBRE_LENGTH) ** 2) - (across / FIBRE_WIDTH) ** 2))
    count, brush = int(rng.integers(*STRIPES)), rng.uniform(0.0, np.pi)
    ramp = np.arange(size) * (2 * np.pi * count / size)
    phase = ramp[:, None] * np.sin(brush) + ramp[None, :] * np.cos(brush)
    stripes = np.sin(phase + rng.uniform(0.0, 2 * np.pi))
    light = 1.0 + CLUMP_CONTRAST * clumps + FIBRE_CONTRAST * fibres + STRIPE_CONTRAST * stripes
    tips = FIBRE_TIPS * np.clip(fibres - 1.0, 0.0, None)[..., None]
    rgb = colour * light[..., None] * (1.0 - tips) + 255.0 * tips
    return np.clip(rgb, 0, 255).astype(np.uint8)


def _noise(rng: np.random.Generator, spectrum: np.ndarray) -> np.ndarray:
    """A square periodic random field with this amplitude spectrum (rfft2 layout), scaled to
    mean 0 and standard deviation 1."""
    white = rng.standard_normal((2, *spectrum.shape), dtype=np.float32)
    field = np.fft.irfft2(spectrum * (white[0] + 1j * white[1]), s=(len(spectrum),) * 2)
    return (field - field.mean()) / max(float(field.std()), 1e-12)


def bear_looks(rng: np.random.Generator, fur: Path) -> Looks:
    """A fur image (a file) on a bear, with a random tint and shape."""
    red, green, blue = rng.uniform(*BEAR_TINT) * rng.uniform(*TINT_HUE, 3)
    x, y, z = rng.uniform(*BEAR_STRETCH, 3)
    return Looks(
        texture=fur,
        rgba=(float(red), float(green), float(blue), 1.0),
        stretch=(float(x), float(y), float(z)),
    )


def restyle(world: World, name: str, looks: Looks) -> int:
    """Make scene object `name` anew with `looks` where the scene put it, with the scene's
    physics; returns its body id, also in `world.objects`. Anew, since EGL does not draw a
    texture set on a loaded body (sim/textures.py)."""
    spec = next(obj for obj in world.scene.objects if obj.name == name)
    world.sim.client.removeBody(world.objects[name])
    world.objects[name] = spawn_object(
        world.sim.client,
        spec.object_class,
        x=spec.x,
        y=spec.y,
        yaw=spec.yaw,
        scale=spec.scale,
        physics=world.scene.physics,
        looks=looks,
    )
    return world.objects[name]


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
