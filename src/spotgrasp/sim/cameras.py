"""Spot's and the arm's cameras: intrinsics and mounting from FACTS.md, rendering, depth noise.

Each camera is an image sensor (colour or grayscale) and a separate depth sensor with its own
resolution, lens and pose, both fixed to URDF links, as on the real robot: the arm's depth sensor
sits ~3 cm from its colour camera, and Spot's front cameras are rolled 90 degrees so their raw
images come out rotated. Poses come from the robot's kinematics and odometry at render time.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache, cached_property
from typing import Literal

import cv2
import numpy as np
import pybullet

from spotgrasp.config import LightConfig
from spotgrasp.geometry import Intrinsics, Pose
from spotgrasp.sim.client import Sim

CameraName = Literal["wrist", "spot_left", "spot_right"]
CAMERA_NAMES: tuple[CameraName, ...] = ("wrist", "spot_left", "spot_right")
CLIP_NEAR, CLIP_FAR = 0.02, 12.0  # m: render clipping planes, beyond every sensor's range
# OpenGL cameras look along -z with y up; our optical frames look along +z with y down.
GL_FROM_OPTICAL = Pose((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0))


@dataclass(frozen=True)
class DepthNoise:
    """RealSense-like depth error (FACTS §1, estimate): sigma = rel_sq * z^2, holes at edges,
    at grazing angles and out of range."""

    rel_sq: float = 0.0075  # 1/m: sigma 3 cm = 1.5% at 2 m
    coarse_share: float = 0.5  # share of the variance that is spatially correlated
    coarse_cell: int = 8  # px: correlation length of that share
    edge_jump: float = 0.05  # relative depth step between neighbours that makes an edge
    edge_drop: float = 0.5  # chance that an edge pixel has no depth
    grazing_cos: float = 0.2  # |cos| of ray-to-surface angle below which depth is lost (~78 deg)
    speckle_drop: float = 0.003  # chance that any pixel has no depth


@dataclass(frozen=True)
class CameraSpec:
    """One camera: where its two sensors are mounted and what they see."""

    name: CameraName
    image_link: str
    depth_link: str
    image: Intrinsics
    depth: Intrinsics
    grayscale: bool
    depth_range: tuple[float, float]
    rolled: bool  # raw images come out rotated 90 degrees (Spot's front cameras)
    # (width, height) its detector reads the raw image at: rendered at this size, not the
    # sensor's, unless the scene asks for the sensor's (cameras.images: sensor)
    read_size: tuple[int, int]

    def image_lens(self, *, zoom: float = 1.0, sensor: bool = False) -> Intrinsics:
        """The lens of the image delivered: the sensor's scaled to `zoom` times the read size
        (a consumer that looks closer, as a detector searching tiles, asks for more), never
        beyond the sensor's own resolution."""
        lens = self.image
        scale = 1.0 if sensor else min(zoom * self.read_size[0] / lens.width, 1.0)
        if scale == 1.0:
            return lens
        if lens.model != "pinhole":
            raise ValueError(f"{self.name}: only a pinhole image can be rendered smaller")
        return lens.scaled(scale)

    @cached_property
    def fisheye_maps(self) -> tuple[np.ndarray, np.ndarray, Intrinsics] | None:
        """Remap tables from a wider pinhole render to the fisheye image, and that render's lens."""
        if self.image.model != "equidistant":
            return None
        lens = self.image
        corners = np.array([[0, 0], [lens.width, 0], [0, lens.height], [lens.width, lens.height]])
        rays = lens.rays(corners)
        focal = PINHOLE_RENDER_FOCAL
        half_w = int(np.ceil(np.max(np.abs(rays[:, 0])) * focal)) + 2
        half_h = int(np.ceil(np.max(np.abs(rays[:, 1])) * focal)) + 2
        render = Intrinsics(2 * half_w, 2 * half_h, focal, focal, half_w, half_h)
        # pixel centres sit at index + 0.5 in lens coordinates, at the index in cv2.remap's
        u, v = np.meshgrid(np.arange(lens.width) + 0.5, np.arange(lens.height) + 0.5)
        pix = render.project(lens.rays(np.stack([u.ravel(), v.ravel()], axis=1))) - 0.5
        shape = (lens.height, lens.width)
        return (
            pix[:, 0].reshape(shape).astype(np.float32),
            pix[:, 1].reshape(shape).astype(np.float32),
            render,
        )


# Spot front cameras: grayscale pinhole-equivalent f 329 px, 88 deg across 640 px (FACTS §2). As an
# equidistant fisheye with the same 88 deg, f = 320 / 0.7686 rad = 416 px.
SPOT_GRAY = Intrinsics(640, 480, 416.0, 416.0, 317.0, 242.0, "equidistant")
SPOT_DEPTH = Intrinsics(424, 240, 216.0, 216.0, 212.0, 120.0)
PINHOLE_RENDER_FOCAL = 329.0  # px: keeps the fisheye's centre resolution in the pinhole render

CAMERAS: dict[CameraName, CameraSpec] = {
    # Kinova vision module (FACTS §1): colour 1280x720 f 1298, depth 480x270 f 360, 0.18-4 m
    "wrist": CameraSpec(
        "wrist",
        "camera_color_frame",
        "camera_depth_frame",
        Intrinsics.centred(1280, 720, 1298.0),
        Intrinsics.centred(480, 270, 360.0),
        grayscale=False,
        depth_range=(0.18, 4.0),
        rolled=False,
        read_size=(
            512,
            288,
        ),  # the wrist detector's input (perception/datasets/data.py), 0.4 x sensor
    ),
    # Spot front-left looks front-right and vice versa (FACTS §2); depth 0.3-4 m
    "spot_left": CameraSpec(
        "spot_left",
        "frontleft_gray_optical",
        "frontleft_depth_optical",
        SPOT_GRAY,
        SPOT_DEPTH,
        grayscale=True,
        depth_range=(0.3, 4.0),
        rolled=True,
        read_size=(640, 480),  # the Spot detector reads the whole image
    ),
    "spot_right": CameraSpec(
        "spot_right",
        "frontright_gray_optical",
        "frontright_depth_optical",
        SPOT_GRAY,
        SPOT_DEPTH,
        grayscale=True,
        depth_range=(0.3, 4.0),
        rolled=True,
        read_size=(640, 480),  # the Spot detector reads the whole image
    ),
}


class FrameLost(RuntimeError):
    """A frame that never arrived (a fault on purpose: spotgrasp/faults.py)."""


@dataclass(frozen=True)
class CameraFrame:
    """What one camera delivered at one instant, with the poses the robot believed."""

    camera: CameraName
    time: float
    image: np.ndarray  # H x W x 3 RGB or H x W gray, uint8, raw (Spot's still rotated)
    depth_mm: np.ndarray  # uint16 millimetres along the optical axis; 0 = no depth
    image_intrinsics: Intrinsics
    depth_intrinsics: Intrinsics
    image_pose: Pose  # optical frame in odom
    depth_pose: Pose
    image_segmentation: np.ndarray | None = None  # body id per pixel, -1 = none (ground truth)
    depth_segmentation: np.ndarray | None = None


@dataclass(frozen=True)
class Shot:
    """An image as the camera delivers it: raw orientation, its lens, the body-id segmentation
    if asked for (ground truth, for labelling)."""

    image: np.ndarray
    lens: Intrinsics
    segmentation: np.ndarray | None


def camera_buffers(
    sim: Sim, pose: Pose, lens: Intrinsics, light: LightConfig, *, segmentation: bool
) -> tuple:
    """pybullet's render of a pinhole view from an optical-frame pose, read back: (rgba, depth
    buffer, segmentation), each H x W."""
    view = (pose @ GL_FROM_OPTICAL).inverse().matrix
    flags = 0 if segmentation else pybullet.ER_NO_SEGMENTATION_MASK
    sim.draw_shadows(light.shadows)
    _, _, rgba, depth_buffer, seg = sim.client.getCameraImage(
        lens.width,
        lens.height,
        viewMatrix=view.T.ravel().tolist(),
        projectionMatrix=_projection(lens).T.ravel().tolist(),
        renderer=sim.render_flag,
        flags=flags,
        lightDirection=list(light.direction),
        lightAmbientCoeff=light.ambient,
        lightDiffuseCoeff=light.diffuse,
        lightSpecularCoeff=light.specular,
        shadow=int(light.shadows),
    )
    shape = (lens.height, lens.width)
    return np.reshape(rgba, (*shape, 4)), np.reshape(depth_buffer, shape), np.reshape(seg, shape)


def render_depth(
    sim: Sim, pose: Pose, lens: Intrinsics, light: LightConfig, *, segmentation: bool = False
) -> tuple[np.ndarray, np.ndarray | None]:
    """True depth along the optical axis (m, float32) of a pinhole view, and its body-id
    segmentation if asked for."""
    _, buffer, seg = camera_buffers(sim, pose, lens, light, segmentation=segmentation)
    return metres(buffer), np.asarray(seg, dtype=np.int32) if segmentation else None


def metres(buffer: np.ndarray) -> np.ndarray:
    """An OpenGL depth buffer (non-linear, 0-1) as depth along the optical axis (m, float32)."""
    far, near = np.float32(CLIP_FAR), np.float32(CLIP_NEAR)
    return far * near / (far - (far - near) * np.asarray(buffer, dtype=np.float32))


def render_image(
    sim: Sim,
    spec: CameraSpec,
    pose: Pose,
    light: LightConfig,
    *,
    lens: Intrinsics,
    segmentation: bool = False,
) -> Shot:
    """The camera's image sensor at `lens`: a pinhole render (for a fisheye, a wider pinhole
    render remapped through the lens), in grey levels for a grayscale sensor."""
    maps = spec.fisheye_maps
    drawn = lens if maps is None else maps[2]
    rgba, _, seg = camera_buffers(sim, pose, drawn, light, segmentation=segmentation)
    return sensor_image(spec, lens, rgba, seg if segmentation else None)


def sensor_image(
    spec: CameraSpec, lens: Intrinsics, rgba: np.ndarray, segmentation: np.ndarray | None
) -> Shot:
    """What the image sensor delivers from a render's buffers: colour or grey levels, through
    the fisheye lens if it has one."""
    image = cv2.cvtColor(rgba, cv2.COLOR_RGBA2GRAY if spec.grayscale else cv2.COLOR_RGBA2RGB)
    mask = None if segmentation is None else np.asarray(segmentation, dtype=np.int32)
    if spec.fisheye_maps is not None:
        map_x, map_y, _ = spec.fisheye_maps
        image = cv2.remap(image, map_x, map_y, cv2.INTER_LINEAR)
        if mask is not None:
            mask = cv2.remap(mask, map_x, map_y, cv2.INTER_NEAREST, borderValue=-1)
    return Shot(image, lens, mask)


def _projection(lens: Intrinsics) -> np.ndarray:
    """OpenGL projection for a pinhole with an arbitrary principal point (rows top to bottom)."""
    w, h, n, f = lens.width, lens.height, CLIP_NEAR, CLIP_FAR
    return np.array(
        [
            [2 * lens.fx / w, 0.0, (w - 2 * lens.cx) / w, 0.0],
            [0.0, 2 * lens.fy / h, (2 * lens.cy - h) / h, 0.0],
            [0.0, 0.0, -(f + n) / (f - n), -2 * f * n / (f - n)],
            [0.0, 0.0, -1.0, 0.0],
        ]
    )


def capture(
    sim: Sim,
    spec: CameraSpec,
    *,
    image_pose: Pose,
    depth_pose: Pose,
    light: LightConfig,
    noise: DepthNoise | None,
    rng: np.random.Generator,
    image_lens: Intrinsics | None = None,
    segmentation: bool = False,
) -> CameraFrame:
    """Render both sensors of a camera and apply its lens and depth noise; the image at
    `image_lens` (default: the sensor's)."""
    shot = render_image(
        sim, spec, image_pose, light, lens=image_lens or spec.image, segmentation=segmentation
    )
    depth, depth_seg = render_depth(sim, depth_pose, spec.depth, light, segmentation=segmentation)
    return CameraFrame(
        camera=spec.name,
        time=sim.time,
        image=shot.image,
        depth_mm=sensor_depth_mm(depth, spec.name, noise, rng),
        image_intrinsics=shot.lens,
        depth_intrinsics=spec.depth,
        image_pose=image_pose,
        depth_pose=depth_pose,
        image_segmentation=shot.segmentation,
        depth_segmentation=depth_seg,
    )


def sensor_depth_mm(
    depth: np.ndarray, camera: CameraName, noise: DepthNoise | None, rng: np.random.Generator
) -> np.ndarray:
    """What the depth sensor delivers for a true depth image (m): noise if any, nothing out of
    range, 16-bit millimetres."""
    spec = CAMERAS[camera]
    if noise is not None:
        depth = noisy_depth(depth, spec.depth, noise, rng)
    low, high = spec.depth_range
    depth = np.where((depth >= low) & (depth <= high), depth, 0.0)
    return np.round(depth * 1000.0).astype(np.uint16)


def noisy_depth(
    depth: np.ndarray, lens: Intrinsics, noise: DepthNoise, rng: np.random.Generator
) -> np.ndarray:
    """Range-squared noise, part of it spatially correlated, and holes; 0 marks no depth.
    `lens` is the depth sensor's (a pinhole)."""
    h, w = depth.shape
    depth = depth.astype(np.float32)
    sigma = noise.rel_sq * depth**2
    cells = (max(1, w // noise.coarse_cell), max(1, h // noise.coarse_cell))
    coarse = cv2.resize(rng.standard_normal((cells[1], cells[0]), dtype=np.float32), (w, h))
    fine = rng.standard_normal((h, w), dtype=np.float32)
    share = noise.coarse_share
    out = depth + sigma * (
        np.sqrt(share) * coarse / max(coarse.std(), 1e-9) + np.sqrt(1 - share) * fine
    )
    holes = rng.random((h, w), dtype=np.float32) < noise.speckle_drop
    holes |= _edges(depth, noise.edge_jump) & (
        rng.random((h, w), dtype=np.float32) < noise.edge_drop
    )
    holes |= _grazing_cosine(depth, lens) < noise.grazing_cos
    return np.where(holes, 0.0, out)


def _edges(depth: np.ndarray, jump: float) -> np.ndarray:
    """Pixels next to a relative depth step larger than `jump`."""
    local_max = cv2.dilate(depth, np.ones((3, 3), np.uint8))
    local_min = cv2.erode(depth, np.ones((3, 3), np.uint8))
    return (local_max - local_min) > jump * depth


def _grazing_cosine(depth: np.ndarray, lens: Intrinsics) -> np.ndarray:
    """|cos| of the angle between each pixel's viewing ray and the surface normal there, the
    normal being the cross product of the differences between the back-projected neighbours
    either side (P(u+1) - P(u-1) and P(v+1) - P(v-1)).

    Written in the depths alone: with P = z r and a pinhole's r(u +- 1) = r +- (1/fx, 0, 0),
    the difference is (z+ - z-) r + (z+ + z-) (1/fx, 0, 0), and the cross product's dot with r
    is the product of the two sums. That is four single-channel filters instead of filtering
    the points' three channels (2.3 -> 0.7 ms for a wrist depth image)."""
    along_x, along_y, length = _pixel_rays(lens)
    step = np.array([[-1.0, 0.0, 1.0]], np.float32)
    total = np.abs(step)
    diff_u, sum_u = cv2.filter2D(depth, -1, step), cv2.filter2D(depth, -1, total)
    diff_v, sum_v = cv2.filter2D(depth, -1, step.T), cv2.filter2D(depth, -1, total.T)
    nx = -lens.fx * diff_u * sum_v
    ny = -lens.fy * sum_u * diff_v
    both = sum_u * sum_v
    nz = both - along_x * nx - along_y * ny
    return np.abs(both) / (np.sqrt(nx * nx + ny * ny + nz * nz) * length + 1e-12)


@cache
def _pixel_rays(lens: Intrinsics) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A pinhole's viewing rays (x, y, 1) at z = 1 through each pixel centre: x, y, |ray|."""
    if lens.model != "pinhole":
        raise ValueError("the grazing test needs a pinhole depth lens")
    u, v = np.meshgrid(np.arange(lens.width) + 0.5, np.arange(lens.height) + 0.5)
    rays = lens.rays(np.stack([u.ravel(), v.ravel()], axis=1)).astype(np.float32)
    rays = rays.reshape(lens.height, lens.width, 3)
    return rays[:, :, 0], rays[:, :, 1], np.linalg.norm(rays, axis=2)
