"""One randomised scene of a synthetic detector dataset, rendered as a job (synth.py
runs them): a `World` with a bear (most of the time, mostly in a random fur, tint and shape),
catalogue distractors and pybullet_data's procedural shapes as unlabelled clutter, a random
floor and light; several views per scene with the robot, the camera and every object re-posed.
Boxes come from the segmentation masks (visible pixels only). Everything derives from the
dataset's seed and the scene's index.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

from spotgrasp.config import parse_scene
from spotgrasp.geometry import SE2
from spotgrasp.perception.datasets import synth_looks
from spotgrasp.perception.datasets.composite import paste_on_photo, pick_backdrop
from spotgrasp.perception.datasets.data import (
    CLASSES,
    TARGET_CLASS,
    CameraProfile,
    VocAnnotation,
    VocObject,
)
from spotgrasp.sim import randomise
from spotgrasp.sim.cameras import CAMERAS, CameraName
from spotgrasp.sim.robot import ARM_POSES, LOOK_POSE
from spotgrasp.sim.world import World

VIEWS_PER_SCENE = 4  # views per World: building one costs ~3 renders
SCALE_JITTER = 0.2  # object scale 1 +- 20 % (issue 3)
CLUTTER_SCALE = (0.5, 2.5)  # random_urdfs are 0.10-0.16 m at scale 1 (measured): 5-40 cm
P_BEAR_IN_VIEW = 0.95
P_TIPPED = 0.15  # objects lying on a side rather than upright
P_OCCLUDER = 0.3  # a distractor placed between the camera and the bear
MIN_SPACING = 0.25  # m between object centres
PLACEMENT_TRIES = 25
OBJECT_HEIGHT = 0.12  # m: typical centre height of an object above the floor
VIEW_MARGIN = 0.15  # share of the image size an object centre may lie outside it (truncation)
# edge mix: a bear cut by a border (top, bottom, left, right: the top most, where the look pose's
# far range lies, issue 24), its centre from 0.3 of its apparent size outside the border to 0.45
# inside (20-95 % of it in view); its apparent size from its 0.23 x 0.19 x 0.28 m (FACTS §3)
EDGE_SIDES = (0.4, 0.2, 0.2, 0.2)
EDGE_CUT = (-0.3, 0.45)
BEAR_SIZE = 0.25  # m
MIN_RAY_DROP = 0.02  # a ray to place a bear by must point down at least this much (unit z)
# wrist views: joint noise around the look pose (pan j1, pitch j2/j4/j6), and accepted camera
# pitch (z of the optical axis): from 5 deg to 58 deg down, so the floor fills the view
ARM_JITTER = np.array([0.5, 0.3, 0.0, 0.35, 0.0, 0.6, 0.0])
AXIS_Z_RANGE = (-0.85, -0.08)
JPEG_QUALITY = (75, 95)
# labels: boxes at the stored (input) resolution
DROP_SIDE_PX = 2.0  # smaller instances are dropped
DIFFICULT_SIDE_PX = 6.0  # smaller ones are kept but marked difficult
DIFFICULT_VISIBLE = 0.3  # visible box / projected 3D box area below this: heavily occluded


RenderSize = Literal["sensor", "consumer"]


@dataclass(frozen=True)
class SceneMix:
    """What the scenes of a dataset hold."""

    p_bear: float  # share of scenes with a bear; the rest teach what is not a bear
    distractors: tuple[int, int]  # catalogue objects per scene, both ends included
    p_distractor_in_view: float
    bear_distance: tuple[float, float] | None = None  # m from the camera; None: the profile's
    bear_at_edge: bool = False  # the bear in view is cut by the image border (EDGE_CUT)
    clutter: tuple[int, int] = (0, 6)  # unlabelled procedural shapes per scene, both ends included
    p_clutter_in_view: float = 0.7


MIXES: dict[str, SceneMix] = {
    "standard": SceneMix(0.85, (0, 5), 0.75),
    # hard negatives: boxes, mugs and the rest of the catalogue, many and in view, near and far
    "cluttered": SceneMix(0.7, (3, 8), 0.95),
    # the wrist model's far range, where a bear is 20-40 px wide
    "far": SceneMix(0.85, (0, 5), 0.75, bear_distance=(3.5, 6.0)),
    # hard negatives of another kind: the wrist model's false bears are procedural shapes
    "junk": SceneMix(0.7, (0, 5), 0.75, clutter=(6, 12), p_clutter_in_view=0.95),
    # bears cut by the image border, labelled with their visible box (issue 24)
    "edge": SceneMix(0.95, (0, 5), 0.75, bear_at_edge=True),
}


@dataclass
class _Thing:
    body: int
    kind: str  # bear | distractor | clutter
    label: str | None  # class name, None for clutter


@dataclass(frozen=True)
class SceneSettings:
    """What every scene of a dataset reads: sent once to each job, on any machine."""

    profile: CameraProfile
    mix: SceneMix
    seed: int
    textures: tuple[tuple[str, bytes], ...]  # floor images: (file name, contents)
    # sensor: each image rendered at the sensor's resolution, then shrunk to the input size (as
    # a real camera's); consumer: at the size the simulated robot renders it (cameras.images)
    render: RenderSize = "sensor"
    looks: synth_looks.Looks = "training"
    backdrops: tuple[bytes, ...] = ()  # photos (JPEG) to paste views onto (composite.py)


@dataclass(frozen=True)
class Sample:
    """One image's three VOC files, encoded in the worker and written by the run."""

    jpeg: bytes
    mask_png: bytes
    annotation: VocAnnotation


def render_scene(settings: SceneSettings, job: tuple[int, int]) -> tuple[str, list[Sample]]:
    """Build randomised World `scene_index` and render `views` views of it; the renderer used
    and the samples (a job: it reads nothing but its arguments)."""
    scene_index, views = job
    profile, mix, seed = settings.profile, settings.mix, settings.seed
    rng = np.random.default_rng([seed, scene_index])
    objects = []
    if rng.random() < mix.p_bear:
        objects.append(("bear", TARGET_CLASS))
    low, high = mix.distractors
    for i in range(rng.integers(max(low, 0 if objects else 1), high + 1)):
        objects.append((f"d{i}", str(rng.choice(CLASSES[1:]))))
    scene = parse_scene(
        {
            "name": f"synthetic_{seed}_{scene_index}",
            "seed": int(rng.integers(2**31)),
            "objects": [
                {"name": n, "class": c, "x": 50.0 + 3 * i, "y": 50.0, "scale": _scale(rng)}
                for i, (n, c) in enumerate(objects)
            ],
            "target": objects[0][0],
            "floor": {"texture": None},
        }
    )
    samples = []
    with World(scene, settle=False) as world, tempfile.TemporaryDirectory() as folder:
        if objects[0][1] == TARGET_CLASS:
            synth_looks.dress_bear(world, objects[0][0], seed, scene_index, Path(folder))
        things = [
            _Thing(world.objects[n], "bear" if c == TARGET_CLASS else "distractor", c)
            for n, c in objects
        ]
        low, high = mix.clutter
        for _ in range(rng.integers(low, high + 1)):
            body = randomise.spawn_clutter(
                world,
                int(rng.integers(randomise.RANDOM_URDF_COUNT)),
                rgba=(*rng.uniform(0.05, 1.0, 3), 1.0),
                scale=float(rng.uniform(*CLUTTER_SCALE)),
            )
            things.append(_Thing(body, "clutter", None))
        synth_looks.paint_floor(world, settings.looks, settings.textures, Path(folder), rng)
        for view in range(views):
            sim_camera: CameraName = profile.cameras[int(rng.integers(len(profile.cameras)))]
            _pose_robot(world, sim_camera, rng)
            _place_things(world, sim_camera, things, rng, profile.distance, mix)
            light = synth_looks.light(settings.looks, rng)
            lens = CAMERAS[sim_camera].image_lens(sensor=settings.render == "sensor")
            image, seg = randomise.render_labelled(world, sim_camera, light, lens=lens)
            image_id = f"{seed:04d}_{scene_index:05d}_{view}"
            shot = (image, seg, lens, pick_backdrop(settings.backdrops, rng))
            samples.append(_label(image_id, profile, sim_camera, world, things, shot, rng))
        return world.sim.renderer, samples


def _scale(rng: np.random.Generator) -> float:
    return float(rng.uniform(1.0 - SCALE_JITTER, 1.0 + SCALE_JITTER))


def _pose_robot(world: World, camera: CameraName, rng: np.random.Generator) -> None:
    """Random base heading and arm pose; for the wrist camera, one whose view holds the floor."""
    base = SE2(0.0, 0.0, float(rng.uniform(-np.pi, np.pi)))
    if camera != "wrist":
        preset = ARM_POSES[str(rng.choice(sorted(ARM_POSES)))]
        world.robot.reset_pose(base, np.asarray(preset) + rng.uniform(-0.2, 0.2, 7))
        return
    for _ in range(PLACEMENT_TRIES):
        arm = np.asarray(LOOK_POSE) + rng.uniform(-1.0, 1.0, 7) * ARM_JITTER
        world.robot.reset_pose(base, arm)
        axis_z = randomise.camera_pose(world, camera).rotation.apply([0.0, 0.0, 1.0])[2]
        if AXIS_Z_RANGE[0] <= axis_z <= AXIS_Z_RANGE[1]:
            return
    world.robot.reset_pose(base, LOOK_POSE)


def _place_things(world, camera, things, rng, distance, mix) -> None:
    """Put each object at a random distance in (or near) the camera's view; maybe an occluder."""
    pose = randomise.camera_pose(world, camera)
    lens = CAMERAS[camera].image
    axis = pose.rotation.apply([0.0, 0.0, 1.0])
    heading = np.arctan2(axis[1], axis[0])
    placed: list[np.ndarray] = []
    bear_xy = None
    p_in_view = {
        "bear": P_BEAR_IN_VIEW,
        "distractor": mix.p_distractor_in_view,
        "clutter": mix.p_clutter_in_view,
    }
    for thing in things:
        xy = None
        in_view = rng.random() < p_in_view[thing.kind]
        if thing.kind == "distractor" and bear_xy is not None and rng.random() < P_OCCLUDER:
            along = rng.uniform(0.5, 0.9)
            xy = pose.position[:2] + along * (bear_xy - pose.position[:2])
            xy = xy + rng.uniform(-0.15, 0.15, 2)
        span = mix.bear_distance if thing.kind == "bear" and mix.bear_distance else distance
        at_edge = in_view and thing.kind == "bear" and mix.bear_at_edge
        for _ in range(PLACEMENT_TRIES if xy is None else 0):
            if at_edge:
                candidate = floor_spot_at_edge(pose, lens, distance, rng)
            else:
                candidate = _on_floor(pose, heading, span if in_view else None, rng)
            if candidate is None:
                continue
            if any(np.linalg.norm(candidate - p) < MIN_SPACING for p in placed):
                continue
            if np.hypot(*candidate) < 0.6:  # inside Spot's body
                continue
            point = np.array([*candidate, OBJECT_HEIGHT])
            if in_view and not at_edge and not _in_view(pose, lens, point):
                continue
            xy = candidate
            break
        if xy is None:
            xy = np.array([60.0 + len(placed), 60.0])  # out of sight, beyond the clip plane
        yaw = Rotation.from_euler("z", rng.uniform(0.0, 2 * np.pi))
        if rng.random() < P_TIPPED:
            side = Rotation.from_euler(str(rng.choice(["x", "y"])), rng.choice([-1, 1]) * np.pi / 2)
            yaw = yaw * side
        randomise.place_on_floor(world, thing.body, x=xy[0], y=xy[1], quaternion=yaw.as_quat())
        placed.append(xy)
        if thing.kind == "bear":
            bear_xy = xy


def _on_floor(pose, heading: float, span, rng: np.random.Generator) -> np.ndarray | None:
    """A random floor spot `span` (m) from the camera and near its heading, or anywhere within
    8 m when `span` is None (out of view); None when the draw lies under the camera."""
    d = rng.uniform(*span) if span is not None else rng.uniform(0.5, 8.0)
    height = pose.position[2] - OBJECT_HEIGHT
    if d <= abs(height):
        return None
    ground = np.sqrt(d**2 - height**2)
    bearing = heading + rng.uniform(-1.0, 1.0) * (0.8 if span is not None else np.pi)
    return pose.position[:2] + ground * np.array([np.cos(bearing), np.sin(bearing)])


def floor_spot_at_edge(pose, lens, span, rng: np.random.Generator) -> np.ndarray | None:
    """A floor spot where a bear is cut by a random border of the image (EDGE_CUT of its
    apparent size across it), `span` (m) from the camera; None when there is none on that ray."""
    side = int(rng.choice(4, p=EDGE_SIDES))
    along, cut = rng.uniform(0.1, 0.9), rng.uniform(*EDGE_CUT)
    distance = 0.0
    for _ in range(2):  # the apparent size needs the distance, which the ray gives
        inward = cut * (lens.fx * BEAR_SIZE / distance if distance else 0.0)
        u, v = along * lens.width, along * lens.height
        pixel = [
            (u, inward),
            (u, lens.height - inward),
            (inward, v),
            (lens.width - inward, v),
        ][side]
        ray = pose.rotation.apply(lens.rays(np.array([pixel]))[0])
        ray /= np.linalg.norm(ray)
        if ray[2] > -MIN_RAY_DROP:
            return None
        point = pose.position + ray * (OBJECT_HEIGHT - pose.position[2]) / ray[2]
        distance = float(np.linalg.norm(point - pose.position))
    return point[:2] if span[0] <= distance <= span[1] else None


def _in_view(pose, lens, point: np.ndarray) -> bool:
    local = pose.inverse().apply(point)
    if local[2] <= 0.05:
        return False
    u, v = lens.project(local)[0]
    mu, mv = VIEW_MARGIN * lens.width, VIEW_MARGIN * lens.height
    return -mu <= u <= lens.width + mu and -mv <= v <= lens.height + mv


def _label(image_id, profile, sim_camera, world, things, shot, rng) -> Sample:
    """Boxes from the masks, sensor effects, and the three files of one VOC sample; `shot` is
    the raw image, its segmentation, its lens and a photo to paste it onto (or None)."""
    image, seg, lens, backdrop = shot
    pose = randomise.camera_pose(world, sim_camera)
    if profile.upright is not None:
        image, seg = cv2.rotate(image, profile.upright), cv2.rotate(seg, profile.upright)
    width, height = profile.input_size
    scale = width / image.shape[1]
    small = cv2.resize(image, (width, height), interpolation=cv2.INTER_AREA)
    small_seg = cv2.resize(seg, (width, height), interpolation=cv2.INTER_NEAREST)
    objects, mask = [], np.zeros((height, width), np.uint8)
    for thing in things:
        if thing.label is None:
            continue
        ys, xs = np.nonzero(seg == thing.body)
        if len(xs) == 0:
            continue
        box = np.array([xs.min(), ys.min(), xs.max() + 1, ys.max() + 1], float) * scale
        side = min(box[2] - box[0], box[3] - box[1])
        if side < DROP_SIDE_PX:
            continue
        corners = pose.inverse().apply(randomise.box_corners(world, thing.body))
        visible = 1.0
        if np.all(corners[:, 2] > 0.05):
            uv = lens.project(corners)
            full = np.prod(uv.max(axis=0) - uv.min(axis=0)) * scale**2
            visible = float((box[2] - box[0]) * (box[3] - box[1]) / max(full, 1e-9))
        centre = randomise.box_corners(world, thing.body).mean(axis=0)
        objects.append(
            VocObject(
                name=thing.label,
                box=tuple(float(v) for v in box),
                difficult=bool(side < DIFFICULT_SIDE_PX or visible < DIFFICULT_VISIBLE),
                truncated=bool(
                    box[0] <= 1 or box[1] <= 1 or box[2] >= width - 1 or box[3] >= height - 1
                ),
                distance=float(np.linalg.norm(centre - pose.position)),
            )
        )
        mask[small_seg == thing.body] = len(objects)
    if backdrop is not None:  # the floor and the sky give way to the photo
        small = paste_on_photo(small, ~np.isin(small_seg, (-1, world.floor)), backdrop, rng)
    small = synth_looks.sensor_effects(small, rng)
    quality = int(rng.integers(*JPEG_QUALITY))
    _, jpeg = cv2.imencode(
        ".jpg",
        small if small.ndim == 2 else cv2.cvtColor(small, cv2.COLOR_RGB2BGR),
        [cv2.IMWRITE_JPEG_QUALITY, quality],
    )
    _, mask_png = cv2.imencode(".png", mask)
    ann = VocAnnotation(
        image_id, width, height, 1 if small.ndim == 2 else 3, tuple(objects), sim_camera
    )
    return Sample(jpeg.tobytes(), mask_png.tobytes(), ann)
