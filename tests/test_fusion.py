"""Fusion: measurements average down, outliers are gated out, and a consistent run of them
restarts the track; a stale camera pose cannot move the estimate."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from spotgrasp.config import load_scene
from spotgrasp.geometry import Pose
from spotgrasp.perception.detection.oracle import box_from_mask
from spotgrasp.perception.localisation.fusion import (
    ObjectTrack,
    best_measurement,
    first_in_each_voxel,
    too_wide,
)
from spotgrasp.perception.localisation.localise import LocaliserConfig, Measurement, measure
from spotgrasp.perception.types import Detection
from spotgrasp.sim.world import World

CONFIGS = Path(__file__).resolve().parent.parent / "configs"


def fake(position, *, sigma=0.01, systematic=0.003, time=0.0, camera="wrist") -> Measurement:
    return Measurement(
        camera=camera,
        time=time,
        label="teddy_bear",
        box_xyxy=np.zeros(4),
        position=np.asarray(position, dtype=float),
        covariance=np.eye(3) * (sigma**2 + systematic**2),
        systematic=np.eye(3) * systematic**2,
        method="depth",
        reason="depth",
        origin=np.zeros(3),
        range_m=1.0,
        height_m=0.28,
    )


def test_fusion_averages_noise_but_keeps_the_repeating_error():
    rng = np.random.default_rng(1)
    truth = np.array([2.0, 0.5, 0.14])
    track = ObjectTrack("teddy_bear")
    for i in range(50):
        assert track.update(fake(truth + rng.normal(0, 0.01, 3), time=0.2 * i))
    assert np.linalg.norm(track.position - truth) < 0.006
    std = np.sqrt(np.diag(track.covariance))
    assert np.all(std < 0.005) and np.all(std > 0.003)  # the 3 mm repeating error stays


def test_an_injected_outlier_is_rejected_and_does_not_move_the_estimate():
    track = ObjectTrack("teddy_bear")
    for i in range(5):
        track.update(fake([2.0, 0.5, 0.14], time=0.2 * i))
    before = track.position
    assert not track.update(fake([2.3, 0.4, 0.14], time=1.0))
    assert np.allclose(track.position, before) and track.rejected == 1


def test_consistent_rejections_restart_the_track():
    """A track begun on an outlier is replaced once three measurements agree elsewhere."""
    track = ObjectTrack("teddy_bear")
    track.update(fake([3.0, 0.0, 0.14]))
    results = [track.update(fake([2.0, 0.5, 0.14], time=0.2 * i)) for i in range(1, 4)]
    assert results == [False, False, True]
    assert np.linalg.norm(track.position - [2.0, 0.5, 0.14]) < 1e-6
    assert track.restarts == 1


def test_a_disturbed_track_follows_the_object_where_it_was_pushed():
    """A confident track (mm) rejects a bear pushed 3 cm; told that a grasp may have moved it,
    it takes the next view and forgets the old points."""
    track = ObjectTrack("teddy_bear")
    points = np.array([[2.0, 0.5, 0.2]])
    for i in range(20):
        track.update(
            dataclasses.replace(
                fake([2.0, 0.5, 0.14], sigma=0.002, systematic=0.002, time=0.2 * i),
                points_odom=points,
            )
        )
    pushed = fake([2.03, 0.51, 0.14], sigma=0.002, systematic=0.002, time=4.0)
    assert not track.update(pushed)
    track.disturb(0.05)
    assert len(track.points) == 0 and not track.latest_points
    assert track.update(dataclasses.replace(pushed, time=4.2))
    assert np.linalg.norm(track.position - pushed.position) < 0.003


@pytest.fixture(scope="module")
def spot_frames():
    with World(load_scene(CONFIGS / "spot_camera_teddy.yaml")) as world:
        frames = []
        for _ in range(4):
            frames.append(world.capture("spot_left", segmentation=True))
            world.run(0.2)
        box = box_from_mask(frames[0].image_segmentation, world.objects["bear"])
        yield frames, box, world.object_pose("bear").position


def test_a_stale_pose_measurement_cannot_make_the_estimate_jump(spot_frames):
    """A frame stamped with the pose Spot had before it turned 0.15 rad is gated out."""
    frames, box, truth = spot_frames
    track = ObjectTrack("teddy_bear")
    for frame in frames[:3]:
        assert track.update(measure(frame, box, "teddy_bear"))
    before = track.position
    turn = Pose((0.0, 0.0, 0.0), Rotation.from_euler("z", 0.15).as_quat())
    stale = dataclasses.replace(
        frames[3], image_pose=turn @ frames[3].image_pose, depth_pose=turn @ frames[3].depth_pose
    )
    outlier = measure(stale, box, "teddy_bear")
    assert np.linalg.norm(outlier.position - truth) > 0.1
    assert not track.update(outlier)
    assert np.allclose(track.position, before)
    assert np.linalg.norm(track.position - truth) < 0.03


def test_a_box_far_too_wide_for_a_bear_at_its_range_is_not_the_bear():
    """The bear 3 m ahead of the wrist camera (configs/scene.yaml): its box grown 4x about its
    centre (0.8 m wide there, where the largest bear is 0.3 m) is localised, but not taken for
    the bear; the true box still is."""
    with World(load_scene(CONFIGS / "scene.yaml")) as world:
        frame = world.capture("wrist", segmentation=True)
        box = box_from_mask(frame.image_segmentation, world.objects["bear"])
        truth = world.object_pose("bear").position
    centre, half = (box[:2] + box[2:]) / 2, (box[2:] - box[:2]) / 2
    phantom_box = np.concatenate([centre - 4 * half, centre + 4 * half])
    config = LocaliserConfig()
    phantom = measure(frame, phantom_box, "teddy_bear", config)
    assert phantom is not None and too_wide(frame, phantom, config)
    assert not too_wide(frame, measure(frame, box, "teddy_bear", config), config)
    both = [Detection("teddy_bear", 0.9, phantom_box), Detection("teddy_bear", 0.6, box)]
    chosen = best_measurement(frame, both, ObjectTrack("teddy_bear"), config)
    assert np.linalg.norm(chosen.position - truth) < 0.05
    assert best_measurement(frame, both[:1], ObjectTrack("teddy_bear"), config) is None


def test_track_accumulates_object_points(spot_frames):
    frames, box, _ = spot_frames
    track = ObjectTrack("teddy_bear")
    for frame in frames[:2]:
        track.update(measure(frame, box, "teddy_bear"))
    assert set(track.latest_points) == {"spot_left"}
    assert len(track.points) >= len(track.latest_points["spot_left"]) * 0.5


def test_voxel_thinning_keeps_the_first_point_of_each_voxel_as_np_unique_does():
    rng = np.random.default_rng(0)
    points = rng.normal(scale=0.02, size=(3000, 3))
    points[rng.integers(0, 3000, 1000)] = points[rng.integers(0, 3000, 1000)]  # shared voxels
    _, first = np.unique(np.floor(points / 0.005), axis=0, return_index=True)
    kept = first_in_each_voxel(points, 0.005)
    np.testing.assert_array_equal(kept, np.sort(first))
    assert 0 < len(kept) < len(points)
    assert len(first_in_each_voxel(points[:0], 0.005)) == 0
