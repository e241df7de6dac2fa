"""The localiser against the scenes it sees: geometry round trips, accuracy on the shipped scenes,
the floor-ray fallback, and the recording of measurements. Boxes are oracle boxes (masks)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from spotgrasp.bench.localisation import redraw_depth_noise
from spotgrasp.config import load_scene
from spotgrasp.geometry import Intrinsics, Pose, wrap_angle
from spotgrasp.inprocess.runs import run_localise
from spotgrasp.perception.detection.oracle import ORACLE_BOXES, box_from_mask
from spotgrasp.perception.localisation.depth_points import registered_depth
from spotgrasp.perception.localisation.localise import (
    BARE_FLOOR,
    LocaliserConfig,
    horizontal_unit,
    measure,
)
from spotgrasp.perception.maps.obstacles import measure_others
from spotgrasp.perception.types import Detection
from spotgrasp.record import Recorder, measurement_path, recorded_entity_paths
from spotgrasp.sim.cameras import CAMERAS
from spotgrasp.sim.robot import LOOK_CLOSE_POSE
from spotgrasp.sim.world import World
from spotgrasp.tasks.perceive import trained_boxes

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
LENSES = [CAMERAS["wrist"].image, CAMERAS["wrist"].depth, CAMERAS["spot_left"].image]


@pytest.mark.parametrize("lens", LENSES, ids=["wrist_colour", "wrist_depth", "spot_fisheye"])
def test_back_projecting_a_projected_point_returns_it(lens: Intrinsics):
    rng = np.random.default_rng(0)
    points = np.column_stack([rng.uniform(-0.5, 0.5, (50, 2)), rng.uniform(0.3, 4.0, 50)])
    pixels = lens.project(points)
    assert np.allclose(lens.back_project(pixels, points[:, 2]), points, atol=1e-9)


def test_registration_maps_a_depth_point_to_its_image_pixel():
    """A point seen by the depth sensor lands on the image pixel the image sensor sees it at."""
    spec = CAMERAS["wrist"]
    image_pose = Pose.identity()
    depth_pose = Pose((0.0275, 0.0096, 0.0), (0.0, 0.0, 0.0, 1.0))  # ~3 cm apart (FACTS §1)
    target = np.array([0.2, -0.1, 2.0])  # in the image sensor's optical frame
    pixel = spec.depth.project(depth_pose.inverse().apply(target))[0]
    depth_mm = np.zeros((spec.depth.height, spec.depth.width), np.uint16)
    col, row = np.floor(pixel).astype(int)
    depth_mm[row, col] = round(depth_pose.inverse().apply(target)[2] * 1000)
    frame = _synthetic_frame(spec, image_pose, depth_pose, depth_mm)
    points, pixels, _ = registered_depth(frame)
    assert len(points) == 1
    expected = spec.image.project(target)[0]
    # the depth pixel's centre is within half a depth pixel (3.6 colour px) of the target
    assert np.linalg.norm(pixels[0] - expected) < 0.5 * spec.image.fx / spec.depth.fx * 1.5


def _synthetic_frame(spec, image_pose, depth_pose, depth_mm):
    from spotgrasp.sim.cameras import CameraFrame

    return CameraFrame(
        camera=spec.name,
        time=0.0,
        image=np.zeros((spec.image.height, spec.image.width, 3), np.uint8),
        depth_mm=depth_mm,
        image_intrinsics=spec.image,
        depth_intrinsics=spec.depth,
        image_pose=image_pose,
        depth_pose=depth_pose,
    )


@pytest.fixture(scope="module")
def spot_shot():
    """Spot's front-left camera looking at the bear 1.2 m ahead (configs/spot_camera_teddy)."""
    with World(load_scene(CONFIGS / "spot_camera_teddy.yaml")) as world:
        frame = world.capture("spot_left", segmentation=True)
        box = box_from_mask(frame.image_segmentation, world.objects["bear"])
        yield world, frame, box, world.object_pose("bear").position


@pytest.mark.parametrize(
    ("scene", "camera"), [("scene.yaml", "wrist"), ("spot_camera_teddy.yaml", "spot_left")]
)
def test_estimate_within_3_cm_in_shipped_scenes(scene, camera):
    """configs/scene.yaml: the bear 3 m ahead, realistic depth noise; spot_camera_teddy: 1.2 m."""
    result = run_localise(
        load_scene(CONFIGS / scene),
        camera=camera,
        frames=2,
        recorder=Recorder.disabled(),
        boxes=ORACLE_BOXES,
    )
    assert result["detector"] == "oracle boxes"
    assert all(m["method"] == "depth" for m in result["measurements"])
    assert result["error_m"] < 0.03
    distance = np.linalg.norm(np.subtract(result["truth_odom"][:2], [0.0, 0.0]))
    assert distance == pytest.approx(3.0 if camera == "wrist" else 1.2, abs=0.1)


@pytest.mark.parametrize(
    ("camera", "arm", "x", "y", "yaw"),
    [("spot_left", "look", 1.2, -0.25, yaw) for yaw in (0.0, 1.6, 3.1, 4.7)]
    + [("wrist", list(LOOK_CLOSE_POSE), 0.6, 0.0, 3.0)],
)
def test_the_bears_shape_gives_its_centre_and_heading_up_close(make_scene, camera, arm, x, y, yaw):
    """With realistic depth noise, 0.9 m from Spot's front-left camera or 0.5 m below the wrist
    camera, the bear's surface fitted to its points puts the centre within 5 mm (1-3 mm
    measured) and finds which way it faces; the shape prior alone is 0.6-2.3 cm off here (the
    bear's legs stick out in front)."""
    bear = {"name": "bear", "class": "teddy_bear", "x": x, "y": y, "yaw": yaw}
    with World(make_scene([bear], depth="realistic", seed=3, robot={"arm": arm})) as world:
        frame = world.capture(camera, segmentation=True)
        box = box_from_mask(frame.image_segmentation, world.objects["bear"])
        truth = world.object_pose("bear").position
    fitted = measure(frame, box, "teddy_bear")
    assert fitted.yaw is not None
    assert abs(wrap_angle(fitted.yaw - yaw)) < np.radians(20)
    assert np.linalg.norm(fitted.position - truth) < 0.005
    assert fitted.to_json()["yaw"] == pytest.approx(fitted.yaw, abs=1e-3)


def test_far_noisy_depth_falls_back_to_the_shape_prior(make_scene):
    """3 m from the wrist camera the points' noise (~6 cm) hides the shape: no fit, no heading."""
    with World(make_scene(depth="realistic")) as world:
        frame = world.capture("wrist", segmentation=True)
        box = box_from_mask(frame.image_segmentation, world.objects["bear"])
    measurement = measure(frame, box, "teddy_bear")
    assert measurement.method == "depth" and measurement.yaw is None
    assert measurement.point_sigma_m > LocaliserConfig().shape_fit_max_noise


@pytest.fixture(scope="module")
def far_wrist_draws(make_scene):
    """The bear 3 m from the wrist camera: its clean frame and 30 draws of depth noise."""
    with World(make_scene()) as world:
        clean = world.capture("wrist", segmentation=True)
        box = box_from_mask(clean.image_segmentation, world.objects["bear"])
        truth = world.object_pose("bear").position
    rng = np.random.default_rng(0)
    frames = [redraw_depth_noise(clean, "wrist", rng) for _ in range(30)]
    return frames, box, truth


def test_far_away_the_boxs_floor_contact_narrows_the_range(far_wrist_draws):
    """3 m away one frame's correlated depth noise leaves the range uncertain by ~3 cm; where
    the box's bottom meets the floor is independent of it, and the two together scatter less
    along the view, with a covariance that still covers the error."""
    frames, box, truth = far_wrist_draws
    depth_only = LocaliserConfig(contact_gate_chi2=0.0)  # every contact "disagrees"
    view = np.array([*horizontal_unit(truth - frames[0].image_pose.position), 0.0])
    both = [measure(f, box, "teddy_bear") for f in frames]
    alone = [measure(f, box, "teddy_bear", depth_only) for f in frames]
    spread = [np.std([m.position @ view for m in ms]) for ms in (both, alone)]
    assert spread[0] < 0.9 * spread[1]
    assert view @ both[0].covariance @ view < 0.9 * view @ alone[0].covariance @ view
    errors = [np.linalg.norm(m.position - truth) for m in both]
    assert np.median(errors) < 0.03
    squared = [e @ np.linalg.solve(m.covariance, e) for m in both for e in [m.position - truth]]
    assert np.mean(np.array(squared) < 7.815) > 0.85  # inside the 95% ellipsoid (chi-square 3 dof)


def test_a_hidden_bottom_does_not_pull_the_depth_estimate(far_wrist_draws):
    """A box whose lower part is hidden meets the floor ~0.4 m too far: the depth estimate
    ignores it instead of being dragged along the view."""
    frames, box, _ = far_wrist_draws
    hidden = box.copy()
    hidden[3] -= 0.4 * (box[3] - box[1])
    depth_only = LocaliserConfig(contact_gate_chi2=0.0)
    for frame in frames[:5]:
        gated = measure(frame, hidden, "teddy_bear")
        alone = measure(frame, hidden, "teddy_bear", depth_only)
        assert gated.method == "depth"
        np.testing.assert_allclose(gated.position, alone.position)


def test_depth_points_belong_to_the_object(spot_shot):
    world, frame, box, truth = spot_shot
    measurement = measure(frame, box, "teddy_bear")
    low, high = (np.asarray(c) for c in world.sim.client.getAABB(world.objects["bear"]))
    points = measurement.points_odom
    inside = np.all((points > low - 0.01) & (points < high + 0.01), axis=1)
    assert len(points) > 500 and inside.mean() > 0.97


def test_a_box_with_no_depth_falls_back_to_the_floor_ray(spot_shot):
    _, frame, box, truth = spot_shot
    with_depth = measure(frame, box, "teddy_bear")
    blind = dataclasses.replace(frame, depth_mm=np.zeros_like(frame.depth_mm))
    fallback = measure(blind, box, "teddy_bear")
    assert with_depth.method == "depth"
    assert fallback.method == "floor_ray" and "no usable depth" in fallback.reason
    assert len(fallback.points_odom) == 0
    assert np.linalg.norm(fallback.position - truth) < 0.08
    assert np.trace(fallback.covariance) > 3 * np.trace(with_depth.covariance)


def test_a_box_on_bare_floor_says_so_and_is_left_off_the_map(make_scene):
    """Where the depth shows only floor, near enough that the class would have stood clear of
    its noise, a box's floor-ray measurement says so and the map of other objects leaves it out
    (the wrist detector once read a floor tile as a box); the same box over the object measures
    it, and where the depth is missing, or too little to tell (a sliver at the image's edge),
    the floor ray places it as before."""
    box_ahead = [{"name": "box", "class": "box", "x": 2.2, "y": 0.0}]
    scene = make_scene(box_ahead, target="box", depth="realistic")
    with World(scene) as world:
        frame = world.capture("wrist", segmentation=True)
        box = box_from_mask(frame.image_segmentation, world.objects["box"])
    beside = box + np.array([1.5, 0.0, 1.5, 0.0]) * (box[2] - box[0])
    sliver = np.array([beside[0], beside[1], beside[0] + 4.0, beside[1] + 6.0])
    blind = dataclasses.replace(frame, depth_mm=np.zeros_like(frame.depth_mm))
    assert measure(frame, box, "box").method == "depth"
    on_floor = measure(frame, beside, "box")
    assert on_floor.method == "floor_ray" and on_floor.reason == BARE_FLOOR
    assert measure(blind, beside, "box").reason != BARE_FLOOR
    assert measure(frame, sliver, "box").reason != BARE_FLOOR
    config = LocaliserConfig()
    seen = [Detection("box", 0.9, beside), Detection("box", 0.9, box)]
    mapped = measure_others(frame, seen, "teddy_bear", config)
    assert [m.method for m in mapped] == ["depth"]


def test_an_object_beside_the_depth_view_uses_the_floor_ray(make_scene):
    """Spot's depth image is narrower than its grayscale image (FACTS §2)."""
    with World(make_scene([{"name": "bear", "class": "teddy_bear", "x": 1.1, "y": -0.01}])) as w:
        frame = w.capture("spot_left", segmentation=True)
        box = box_from_mask(frame.image_segmentation, w.objects["bear"])
        measurement = measure(frame, box, "teddy_bear")
        truth = w.object_pose("bear").position
    assert measurement.method == "floor_ray"
    assert measurement.reason == "box outside the depth sensor's view"
    assert np.linalg.norm(measurement.position - truth) < 0.08


WHOLE_BOX = dataclasses.replace(LocaliserConfig(), border_margin_px=-np.inf)  # cut taken whole
CHI2_3DOF_95 = 7.815


def _oracle_shot(scene):
    with World(scene) as world:
        frame = world.capture("wrist", segmentation=True)
        box = box_from_mask(frame.image_segmentation, world.objects["bear"])
        return frame, box, world.object_pose("bear").position


@pytest.fixture(scope="module")
def top_edge_shot():
    """configs/edge_teddy.yaml: the wrist image's top border cuts the bear's head 4 m away."""
    return _oracle_shot(load_scene(CONFIGS / "edge_teddy.yaml"))


def test_a_bear_cut_by_the_top_border_is_placed_from_what_is_visible(top_edge_shot):
    """Its depth points and floor contact place it, the class's height stands in for the hidden
    head: 1.9 cm off, inside its 95 % ellipsoid, which is taller than the cut box taken whole
    would claim (the head's height is unseen)."""
    frame, box, truth = top_edge_shot
    measurement = measure(frame, box, "teddy_bear")
    whole = measure(frame, box, "teddy_bear", WHOLE_BOX)
    error = measurement.position - truth
    assert measurement.cut_by == ("top",)
    assert np.linalg.norm(error) < 0.03
    assert error @ np.linalg.solve(measurement.covariance, error) < CHI2_3DOF_95
    assert measurement.covariance[2, 2] > 2 * whole.covariance[2, 2]


def test_a_cut_box_without_depth_needs_its_bottom_in_view(top_edge_shot):
    """Without depth the floor contact places a bear whose top is cut; with its bottom at the
    border too there is nothing to place it by."""
    frame, box, truth = top_edge_shot
    blind = dataclasses.replace(frame, depth_mm=np.zeros_like(frame.depth_mm))
    fallback = measure(blind, box, "teddy_bear")
    assert fallback.method == "floor_ray" and fallback.cut_by == ("top",)
    assert np.linalg.norm(fallback.position - truth) < 0.06
    no_bottom = box.copy()
    no_bottom[3] = frame.image_intrinsics.height
    assert measure(blind, no_bottom, "teddy_bear") is None


def test_a_side_the_border_hides_is_completed_from_the_class_width(make_scene):
    """The right border shows 40 % of a bear 2.6 m away: its visible points' centroid is 6.4 cm
    off, the box completed across the hidden side from the bear's width 4 cm."""
    bear = {"name": "bear", "class": "teddy_bear", "x": 2.8, "y": -1.3, "yaw": 0.4}
    frame, box, truth = _oracle_shot(make_scene([bear], depth="realistic"))
    measurement = measure(frame, box, "teddy_bear")
    whole = measure(frame, box, "teddy_bear", WHOLE_BOX)
    error = measurement.position - truth
    assert measurement.cut_by == ("right",)
    assert np.linalg.norm(error) < 0.05
    assert np.linalg.norm(error) < np.linalg.norm(whole.position - truth) - 0.015
    assert error @ np.linalg.solve(measurement.covariance, error) < CHI2_3DOF_95


def test_localise_turns_the_wrist_camera_to_a_bear_at_the_top_edge():
    """configs/edge_teddy.yaml, with the shipped detector: the image's top border cuts the head
    of the bear 4 m from the wrist camera; the cut view places it, the arm turns the camera to
    it once, the centred view holds it whole, and the fused estimate is within 5.5 cm (5.1 cm
    measured, 4.8 cm when EGL drew a shadow map into every image: at 4 m a pixel of the box's
    bottom is ~3 cm of floor)."""
    result = run_localise(
        load_scene(CONFIGS / "edge_teddy.yaml"),
        camera="all",
        frames=5,
        recorder=Recorder.disabled(),
        boxes=trained_boxes(),
    )
    assert [turn["cut_by"] for turn in result["gaze_turns"]] == [["top"]]
    wrist = [m for m in result["measurements"] if m["camera"] == "wrist"]
    assert all(m["method"] is not None and not m["cut_by"] for m in wrist)
    assert result["error_m"] < 0.055


def test_recording_shows_rays_points_and_estimate(tmp_path):
    path = tmp_path / "localise.rrd"
    with Recorder.to_file(path) as recorder:
        run_localise(
            load_scene(CONFIGS / "spot_camera_teddy.yaml"),
            camera="spot_left",
            frames=1,
            recorder=recorder,
            boxes=ORACLE_BOXES,
        )
    entities = recorded_entity_paths(path)
    base = measurement_path("bear", "spot_left")
    assert {f"{base}/ray", f"{base}/points", "world/estimates/bear"} <= entities
    assert "world/cameras/spot_left/detections" in entities
