"""The recorder writes the DESIGN.md §3.4 entity tree, reads back what it logged, and never
replaces a user's file with a half-written one."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from spotgrasp.files import partial_path_for
from spotgrasp.geometry import Intrinsics, Pose
from spotgrasp.record import (
    CameraStream,
    Layout,
    Recorder,
    Shape,
    logged_depth,
    recorded_entity_paths,
    recorded_timelines,
    turn_boxes,
)
from spotgrasp.record.frames import DEPTH_STEP_MM

CONTRACT_PATHS = {
    "world/robot/base",
    "world/robot/shoulder_link",
    "world/objects/bear",
    "world/cameras/wrist",
    "world/cameras/wrist/image",
    "world/cameras/wrist/depth",
    "world/cameras/wrist/detections",
    "world/estimates/bear",
    "world/plan/base_goal",
    "world/plan/ee_path",
    "world/plan/grasp",
}
BASE_POSITIONS = [(0.1, 0.2, 0.46), (0.3, 0.25, 0.46)]
CAMERA_POSE = Pose.from_xyz_rpy((0.4, 0.0, 1.0), (-2.0, 0.0, -np.pi / 2))
DEPTH_POSE = CAMERA_POSE @ Pose((0.0275, 0.0096, 0.0), (0, 0, 0, 1))  # ~3 cm beside colour


@pytest.fixture(autouse=True)
def strict_rerun():
    """Make Rerun raise on bad arguments instead of logging a warning and dropping the data."""
    previous = rr.strict_mode()
    rr.set_strict_mode(True)
    yield
    rr.set_strict_mode(previous)


def record_everything(recorder: Recorder, mesh: Path) -> None:
    """Call every method once or twice, as a two-step run would."""
    here = Pose.identity()
    recorder.log_metadata({"renderer": "tiny", "scene": "test", "seed": 7, "egl": False})
    recorder.send_blueprint(
        Layout(
            cameras=["wrist"],
            upright=[],
            depth_ranges_m={"wrist": (0.18, 4.0)},
            robot_start_xy=(0.0, 0.0),
            target_xy=(2.0, 0.4),
        )
    )
    recorder.log_link_geometry(
        "base",
        [
            Shape("box", (0.445, 0.13, 0.1025), here, (0.9, 0.8, 0.1, 1.0)),
            Shape("sphere", (0.036,), Pose.from_xyz_rpy((0.3, 0.1, -0.4), (0, 0, 0))),
        ],
    )
    recorder.log_link_geometry(
        "shoulder_link",
        [
            Shape("cylinder", (0.05, 0.12), here),
            Shape("capsule", (0.045, 0.2), Pose.from_xyz_rpy((0, 0, 0.1), (np.pi / 2, 0, 0))),
        ],
    )
    recorder.log_object_geometry(
        "bear", [Shape("mesh", (3.0, 3.0, 3.0), here, mesh_path=str(mesh))]
    )
    colour = Intrinsics.centred(32, 24, 30.0)
    depth = Intrinsics.centred(16, 12, 10.0)
    for step, base in enumerate(BASE_POSITIONS):
        recorder.set_time(step=step, sim_time=step / 240.0)
        shoulder = Pose(np.add(base, (0.2, 0.0, 0.1)), (0, 0, 0, 1))
        recorder.log_link_poses({"base": Pose(base, (0, 0, 0, 1)), "shoulder_link": shoulder})
        recorder.log_object_poses({"bear": Pose((2.0, 0.4, 0.06), (0, 0, 0, 1))})
        recorder.log_camera(
            "wrist",
            intrinsics=colour,
            pose=CAMERA_POSE,
            image=np.full((24, 32, 3), 120, dtype=np.uint8),
            depth_mm=np.full((12, 16), 1500, dtype=np.uint16),
            depth_intrinsics=depth,
            depth_pose=DEPTH_POSE,
            depth_range_m=(0.18, 4.0),
        )
        recorder.log_detections(
            "wrist",
            boxes_xyxy=np.array([[4.0, 5.0, 20.0, 18.0]]),
            labels=["teddy_bear"],
            scores=[0.9],
        )
        recorder.log_estimate(
            "bear", position=np.array([2.0, 0.4, 0.1]), covariance=np.diag([0.01, 0.02, 0.005])
        )
        recorder.log_scalar("base", "speed", 0.5 * step)
    recorder.log_detections("wrist", boxes_xyxy=np.zeros((0, 4)), labels=[])
    recorder.log_estimate("bear", position=np.array([2.0, 0.4, 0.1]))
    recorder.log_base_goal(Pose.from_xyz_rpy((1.2, 0.3, 0.0), (0, 0, 0.2)))
    recorder.log_ee_path(np.array([[0.5, 0.0, 1.0], [1.0, 0.2, 0.6], [2.0, 0.4, 0.3]]))
    recorder.log_grasp(Pose.from_xyz_rpy((2.0, 0.4, 0.15), (np.pi, 0, 0)))


@pytest.fixture
def mesh(tmp_path: Path) -> Path:
    path = tmp_path / "tri.obj"
    path.write_text("v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\n")
    return path


def logged(path: Path, entity: str, column: str) -> list[tuple[bool, object]]:
    """(is_static, value) of every row of one component column at an entity, in log order."""
    rows: list[tuple[bool, object]] = []
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        if chunk.entity_path.lstrip("/") == entity and column in batch.schema.names:
            rows += [(chunk.is_static, value) for value in batch.column(column).to_pylist()]
    return rows


def translations(path: Path, entity: str) -> list[list[float]]:
    return [value[0] for _, value in logged(path, entity, "Transform3D:translation")]


def test_recording_holds_the_contract_tree_and_reads_back(tmp_path: Path, mesh: Path) -> None:
    target = tmp_path / "runs" / "run.rrd"  # parent folder does not exist yet
    with Recorder.to_file(target, recording_name="test") as recorder:
        assert recorder.path == target
        assert rr.get_global_data_recording() is None  # no global Rerun state
        record_everything(recorder, mesh)
    assert target.is_file() and not partial_path_for(target).exists()

    paths = recorded_entity_paths(target)
    assert CONTRACT_PATHS <= paths, CONTRACT_PATHS - paths
    assert "world/objects/bear/mesh_0" in paths and "metrics/base/speed" in paths
    assert {"sim_time", "step"} <= recorded_timelines(target)
    np.testing.assert_allclose(translations(target, "world/robot/base"), BASE_POSITIONS)
    # intrinsics once, at the first frame (static, they would draw a frustum at the origin
    # before it), poses every frame
    for camera in ("world/cameras/wrist", "world/cameras/wrist/depth"):
        pinholes = logged(target, camera, "Pinhole:image_from_camera")
        assert [static for static, _ in pinholes] == [False]
        assert len(translations(target, camera)) == len(BASE_POSITIONS)
    # the depth sensor is posed in the world (not below the colour pinhole: Rerun can't nest them)
    np.testing.assert_allclose(
        translations(target, "world/cameras/wrist/depth")[-1], DEPTH_POSE.position
    )


def test_close_is_idempotent_and_later_calls_are_ignored(tmp_path: Path) -> None:
    recorder = Recorder.to_file(tmp_path / "a.rrd")
    recorder.set_time(step=0, sim_time=0.0)
    recorder.log_scalar("base", "x", 1.0)
    recorder.close()
    recorder.close()
    recorder.log_scalar("base", "x", 2.0)  # after close: dropped, no error
    assert "metrics/base/x" in recorded_entity_paths(tmp_path / "a.rrd")


def test_disabled_recorder_accepts_everything_and_writes_nothing(
    tmp_path: Path, mesh: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    with Recorder.disabled() as recorder:
        assert recorder.path is None and not recorder.enabled
        record_everything(recorder, mesh)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tri.obj"]


def test_failed_run_keeps_existing_file_and_leaves_a_partial(tmp_path: Path) -> None:
    target = tmp_path / "run.rrd"
    with Recorder.to_file(target) as recorder:
        recorder.set_time(step=0, sim_time=0.0)
        recorder.log_link_poses({"base": Pose((1.0, 2.0, 3.0), (0, 0, 0, 1))})
    good = target.read_bytes()

    with pytest.raises(RuntimeError), Recorder.to_file(target) as recorder:
        recorder.set_time(step=0, sim_time=0.0)
        recorder.log_link_poses({"base": Pose((9.0, 9.0, 9.0), (0, 0, 0, 1))})
        raise RuntimeError("physics blew up")

    assert target.read_bytes() == good
    partial = partial_path_for(target)
    assert partial == tmp_path / "run.partial.rrd"
    np.testing.assert_allclose(translations(partial, "world/robot/base"), [[9.0, 9.0, 9.0]])


def test_shape_sizes_are_checked() -> None:
    with pytest.raises(ValueError, match="mesh_path"):
        Shape("mesh", (1.0, 1.0, 1.0), Pose.identity())
    with pytest.raises(ValueError, match="3 numbers"):
        Shape("box", (0.1, 0.2), Pose.identity())


def test_turned_boxes_follow_the_turned_image() -> None:
    """A box drawn around a pixel block lies around the same block after np.rot90."""
    image = np.zeros((4, 6), dtype=np.uint8)
    image[1:3, 4:6] = 255  # rows 1-2, columns 4-5: box (4, 1, 6, 3) in xyxy pixel edges
    box = np.array([[4.0, 1.0, 6.0, 3.0]])
    for turns in range(4):
        turned = np.rot90(image, turns)
        rows, cols = np.nonzero(turned)
        expected = [cols.min(), rows.min(), cols.max() + 1, rows.max() + 1]
        np.testing.assert_allclose(turn_boxes(box, turns, 6, 4)[0], expected)


def test_one_labelled_box_per_object(tmp_path: Path) -> None:
    """The detector suppresses overlaps within a class only: a second box of one object (its
    part, or another class at the same place) is not drawn, and every drawn box is labelled."""
    with Recorder.to_file(tmp_path / "boxes.rrd") as recorder:
        recorder.set_time(step=0, sim_time=0.0)
        recorder.log_detections(
            "wrist",
            boxes_xyxy=np.array(
                [[0, 0, 10, 10], [2, 2, 12, 12], [20, 20, 30, 30], [2, 2, 12, 12], [3, 3, 6, 6]]
            ),
            labels=["teddy_bear", "teddy_bear", "box", "mug", "teddy_bear"],
            scores=[0.4, 0.9, 0.5, 0.3, 0.35],
        )
    (_, labels), *_ = logged(
        tmp_path / "boxes.rrd", "world/cameras/wrist/detections", "Boxes2D:labels"
    )
    assert labels == ["teddy_bear 0.90", "box 0.50"]


def test_depth_colours_span_the_range_in_the_logged_unit(tmp_path: Path) -> None:
    """A floor pixel 0.55 m away lies inside the colour range (not saturated at its end, as a
    range in metres over an image in millimetres would leave it); a rolled camera's depth is
    logged upright too."""
    floor_mm = 550
    depth = np.zeros((12, 16), dtype=np.uint16)  # 0: no depth
    depth[6:, :] = floor_mm
    depth[:6, :8] = 3000
    with Recorder.to_file(tmp_path / "depth.rrd") as recorder:
        recorder.set_time(step=0, sim_time=0.0)
        recorder.log_camera(
            "spot_left",
            intrinsics=Intrinsics.centred(16, 12, 10.0),
            pose=CAMERA_POSE,
            depth_mm=depth,
            depth_range_m=(0.3, 4.0),
            depth_upright_turns=1,
        )
    (raw,) = logged_depth(tmp_path / "depth.rrd", "world/cameras/spot_left/depth")
    low, high = raw.depth_range
    value = raw.pixels[9, 3]
    assert low < value < high
    assert value / raw.meter == pytest.approx(floor_mm / 1000.0, abs=DEPTH_STEP_MM / 1000.0)
    assert (low / raw.meter, high / raw.meter) == pytest.approx((0.3, 4.0))
    np.testing.assert_array_equal(raw.pixels, depth)  # whole centimetres stay exact
    (upright,) = logged_depth(tmp_path / "depth.rrd", "upright/spot_left/depth")
    np.testing.assert_array_equal(upright.pixels, np.rot90(depth))


def test_a_stream_keeps_one_frame_per_period_at_one_size(tmp_path: Path) -> None:
    """A zoomed frame is shrunk to its stream's size (its boxes with it); a second frame in one
    exposure period is not wanted."""
    path = tmp_path / "stream.rrd"
    lens = Intrinsics.centred(32, 24, 30.0)
    with Recorder.to_file(path) as recorder:
        recorder.set_camera_streams({"wrist": CameraStream(5.0, (32, 24))})
        for time, scale in ((0.0, 2), (0.2, 1)):
            recorder.set_time(step=round(time * 240), sim_time=time)
            assert recorder.wants_frame("wrist", time)
            recorder.log_camera(
                "wrist",
                intrinsics=lens.scaled(scale),
                pose=CAMERA_POSE,
                image=np.full((24 * scale, 32 * scale, 3), 120, dtype=np.uint8),
            )
            recorder.log_detections(
                "wrist", boxes_xyxy=np.array([[8.0, 8.0, 24.0, 16.0]]) * scale, labels=["box"]
            )
            assert not recorder.wants_frame("wrist", time + 0.1)
        assert recorder.wants_frame("wrist", 0.4 - 1e-9)  # the boundary opens a new period
    sizes = [value[0] for _, value in logged(path, "world/cameras/wrist", "Pinhole:resolution")]
    assert sizes == [[32.0, 24.0]]  # intrinsics logged once: the zoomed frame's were scaled
    half_sizes = logged(path, "world/cameras/wrist/detections", "Boxes2D:half_sizes")
    np.testing.assert_allclose([value for _, value in half_sizes], [[[8.0, 4.0]]] * 2)


def test_estimates_are_refreshed_with_their_age(tmp_path: Path) -> None:
    path = tmp_path / "estimate.rrd"
    with Recorder.to_file(path) as recorder:
        recorder.set_time(step=0, sim_time=1.0)
        recorder.log_estimate("bear", position=np.array([1.0, 0.0, 0.1]))
        recorder.set_time(step=240, sim_time=2.5)
        recorder.refresh_estimates()
    labels = [value for _, value in logged(path, "world/estimates/bear", "Points3D:labels")]
    assert labels == [["estimate, 0.0 s old"], ["estimate, 1.5 s old"]]
