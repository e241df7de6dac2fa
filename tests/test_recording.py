"""A grasp-dynamic recording as a user opens it: every view of its blueprint shows data, time
plays on sim_time at real-time speed, every camera holds one frame per exposure at one size to
the end, the estimate and the outcome are never stale, depth colours span metres, the plots
cover the run, Spot's images stand upright, and recording a run changes nothing in it."""

from __future__ import annotations

import dataclasses
from collections import defaultdict
from pathlib import Path

import cv2
import numpy as np
import pytest
from rerun.chunk import RrdReader

from spotgrasp.config import load_scene
from spotgrasp.inprocess.run_logger import LOG_EVERY
from spotgrasp.inprocess.runs import run_dynamic_grasp
from spotgrasp.perception.types import Detection
from spotgrasp.record import (
    PLOTS,
    Recorder,
    camera_path,
    logged_depth,
    metric_path,
    recorded_entity_paths,
    upright_path,
)
from spotgrasp.record.frames import PERIOD_SLACK
from spotgrasp.sim.cameras import CAMERA_NAMES, CAMERAS
from spotgrasp.sim.world import World
from spotgrasp.tasks.perceive import TrainedDetectors
from spotgrasp.tasks.run_log import log_frame

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
BLOB, DEPTH_BLOB = "EncodedImage:blob", "EncodedDepthImage:blob"
EVERY_SAMPLE = 0.1  # s: plots are sampled at 20 Hz; the first and last sample lie this near
# the run's ends


def noisy_exact_scene():
    """dynamic_exact (Spot walks exactly to its goals) with realistic depth noise: perception
    draws from the world's random stream, which recording must leave alone."""
    scene = load_scene(CONFIGS / "dynamic_exact.yaml")
    return scene.model_copy(update={"noise": scene.noise.model_copy(update={"depth": "realistic"})})


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, dict, Path]:
    """The same continuous grasp unrecorded and recorded: both results and the recording."""
    detect = TrainedDetectors()
    scene = noisy_exact_scene()
    plain = run_dynamic_grasp(
        scene, strategy="continuous", detect=detect, recorder=Recorder.disabled()
    )
    path = tmp_path_factory.mktemp("recording") / "dynamic.rrd"
    with Recorder.to_file(path) as recorder:
        recorded = run_dynamic_grasp(scene, strategy="continuous", detect=detect, recorder=recorder)
    return plain.to_json(), recorded.to_json(), path


def sim_times(path: Path) -> dict[str, list[float]]:
    """Seconds on the sim_time timeline of every temporal row, per entity path."""
    times: dict[str, list[float]] = defaultdict(list)
    for chunk in RrdReader(path).stream():
        if chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        if "sim_time" not in batch.schema.names:
            continue
        seconds = batch.column("sim_time").cast("int64").to_numpy() / 1e9
        times[chunk.entity_path.lstrip("/")] += seconds.tolist()
    return {entity: sorted(values) for entity, values in times.items()}


def blueprint_views(path: Path) -> dict[str, tuple[str, list[str]]]:
    """Each view of the saved blueprint: its name -> (origin, content queries)."""
    reader = RrdReader(path)
    fields: dict[str, dict[str, object]] = defaultdict(dict)
    for chunk in reader.stream(store=reader.blueprints()[0]):
        batch = chunk.to_record_batch()
        for column in ("ViewBlueprint:space_origin", "ViewBlueprint:display_name"):
            if column in batch.schema.names:
                fields[chunk.entity_path][column] = batch.column(column).to_pylist()[-1][0]
        if "ViewContents:query" in batch.schema.names:
            view = chunk.entity_path.removesuffix("/ViewContents")
            fields[view]["query"] = batch.column("ViewContents:query").to_pylist()[-1]
    return {
        str(f["ViewBlueprint:display_name"]): (
            str(f["ViewBlueprint:space_origin"]).lstrip("/"),
            list(f.get("query", ["$origin/**"])),
        )
        for f in fields.values()
        if "ViewBlueprint:space_origin" in f
    }


def matches(entity: str, pattern: str) -> bool:
    if pattern.endswith("/**"):
        root = pattern.removesuffix("/**")
        return entity == root or entity.startswith(root + "/")
    return entity == pattern


def shown(origin: str, queries: list[str], entities: set[str]) -> set[str]:
    """The entities a view's content queries select (Rerun's `+`/`-` path rules)."""
    selected: set[str] = set()
    for query in queries:
        sign, pattern = ("-", query[2:]) if query.startswith("- ") else ("+", query.lstrip("+ "))
        hits = {e for e in entities if matches(e, pattern.replace("$origin", origin))}
        selected = selected - hits if sign == "-" else selected | hits
    return selected


@pytest.mark.slow
def test_recording_a_run_changes_nothing_in_it(runs):
    plain, recorded, path = runs
    assert recorded.pop("recording") == str(path)
    assert plain.pop("recording") is None
    assert recorded == plain  # outcome, grasp time, phases, where Spot stopped


@pytest.mark.slow
def test_every_view_of_the_blueprint_shows_logged_data(runs):
    path = runs[2]
    entities = recorded_entity_paths(path)  # static ones too: the run's description
    views = blueprint_views(path)
    assert len(views) >= 1 + len(PLOTS) + len(CAMERA_NAMES)
    empty = [name for name, (origin, q) in views.items() if not shown(origin, q, entities)]
    assert not empty, empty


@pytest.mark.slow
def test_every_camera_has_one_frame_per_exposure_to_the_end_of_the_run(runs):
    """The strategy stops looking to go down, close and lift: the recording must not. Each
    exposure period of a camera's rate, from its first frame to the last period the run
    completed, holds exactly one frame (perception's looks and the recorder's own renders never
    both), never silent for a whole period; and each stream keeps one image size."""
    path = runs[2]
    times = sim_times(path)
    end = max(max(t) for t in times.values())
    scene = noisy_exact_scene()
    for camera in CAMERA_NAMES:
        rate = getattr(scene.cameras, camera)
        streams = [camera_path(camera, "image"), camera_path(camera, "depth")]
        if CAMERAS[camera].rolled:
            streams += [upright_path(camera, "image"), upright_path(camera, "depth")]
        for stream in streams:
            column = DEPTH_BLOB if stream.endswith("depth") else BLOB
            periods = [np.floor(t * rate + PERIOD_SLACK) for t, _ in logged(path, stream, column)]
            assert len(periods) == len(set(periods)), stream
            last_closed = np.floor(end * rate + PERIOD_SLACK) - 1
            missing = set(np.arange(min(periods), last_closed + 1)) - set(periods)
            assert not missing, (stream, sorted(missing))
        resolutions = logged(path, camera_path(camera), "Pinhole:resolution")
        assert len(resolutions) == 1, (camera, resolutions)
        width, height = resolutions[0][1][0]
        images = {image.shape[:2] for image in logged_images(path, camera_path(camera, "image"))}
        assert images == {(height, width)}, (camera, images)


@pytest.mark.slow
def test_the_estimate_and_the_outcome_are_never_stale(runs):
    """The estimate from its first look to the run's end, one plot sample apart at most; the
    outcome updated at each phase and, at the end, the values the run returned, its lift the
    judge's and the plotted one's."""
    _, recorded, path = runs
    times = sim_times(path)
    end = max(times["world/robot/base"])
    estimate = times["world/estimates/bear"]
    sample = LOG_EVERY * noisy_exact_scene().sim.timestep
    assert estimate[-1] >= end - sample
    assert np.max(np.diff(estimate)) <= sample + 1e-6
    events = logged(path, "run/events", "TextLog:text")
    phases = {t for t, text in events if text[0].startswith("phase: ")}
    assert len(phases) >= 3 and phases <= set(times["run/outcome"])
    _, final = logged(path, "run/outcome", "TextDocument:text")[-1]
    for key in ("success", "lift_height_m", "failure"):
        assert f"| {key} | {recorded[key]} |" in final[0], key
    # the lift reported, plotted and judged are one quantity (the plot samples it at 20 Hz)
    assert recorded["lift_height_m"] == recorded["judge"]["lift_m"]
    plotted = [row[1][0] for row in logged(path, metric_path("lift", "height"), "Scalars:scalars")]
    assert max(plotted) == pytest.approx(recorded["lift_height_m"], abs=0.005)


@pytest.mark.slow
def test_depth_colours_span_metres_on_a_floor_pixel(runs):
    """Spot's front depth sees the floor ahead: its pixels lie inside the colour range, in the
    unit the image is logged in (not all beyond its end, which colours every pixel red)."""
    for entity in (camera_path("spot_left", "depth"), upright_path("spot_left", "depth")):
        depth = logged_depth(runs[2], entity)[0]
        low, high = depth.depth_range
        floor = np.median(depth.pixels[depth.pixels > 0])
        assert low < floor < high, (entity, floor, depth.depth_range)
        assert 0.3 <= floor / depth.meter <= 4.0


@pytest.mark.slow
def test_time_plays_on_sim_time_at_real_time_speed(runs):
    reader = RrdReader(runs[2])
    panel: dict[str, object] = {}
    for chunk in reader.stream(store=reader.blueprints()[0]):
        batch = chunk.to_record_batch()
        if chunk.entity_path.lstrip("/") == "time_panel":
            columns = [name for name in batch.schema.names if name.startswith("TimePanel")]
            panel |= {name: batch.column(name).to_pylist()[-1][0] for name in columns}
    assert panel["TimePanelBlueprint:timeline"] == "sim_time"
    assert panel["TimePanelBlueprint:playback_speed"] == 1.0


@pytest.mark.slow
def test_the_plots_hold_values_over_the_whole_run(runs):
    path = runs[2]
    times = sim_times(path)
    start = min(times["world/robot/base"])
    end = max(times["world/robot/base"])
    always = [("distance", "base_to_target"), ("distance", "tool_to_target")]
    always += [("base", "speed"), ("gripper", "opening_mm"), ("gripper", "force_N")]
    always += [("lift", "height")]
    for plot, series in always:
        samples = times[metric_path(plot, series)]
        assert samples[0] <= start + EVERY_SAMPLE and samples[-1] >= end - EVERY_SAMPLE, series
        assert np.max(np.diff(samples)) <= EVERY_SAMPLE + 1e-6, series
    # from the first estimate (the first look) to the end; its error until the target is lifted
    assert times[metric_path("estimate", "two_sigma")][-1] >= end - EVERY_SAMPLE
    lifted = times[metric_path("phase", "lift")][0]
    assert times[metric_path("estimate", "error")][-1] >= lifted
    phases = [e for e in times if e.startswith(metric_path("phase", ""))]
    assert {p.rsplit("/", 1)[1] for p in phases} >= {"walk_and_reach", "grasp", "lift"}
    assert max(max(times[p]) for p in phases) >= end - EVERY_SAMPLE
    for plot in PLOTS:
        assert any(e.startswith(f"metrics/{plot}/") for e in times), plot


def test_spots_upright_image_is_the_raw_one_turned_by_its_mounting_roll(tmp_path, make_scene):
    """A point on the floor below one Spot camera's view of another: in the raw image (rolled
    90 degrees) it lies beside it; turned upright, below it; each pixel where np.rot90 puts it,
    and the detection box turned with it."""
    scene = make_scene([{"name": "bear", "class": "teddy_bear", "x": 1.5, "y": 0.0}])
    with World(scene) as world:
        frame = world.capture("spot_left")
    lens, pose = frame.image_intrinsics, frame.image_pose
    ahead = pose.apply(np.array([[0.0, 0.0, 2.0]]))[0]  # 2 m along the optical axis
    below = ahead - [0.0, 0.0, 0.4]
    raw_pixels = lens.project(pose.inverse().apply(np.array([ahead, below])))
    (u_a, v_a), (u_b, v_b) = raw_pixels.astype(int)
    assert abs(u_b - u_a) > abs(v_b - v_a)  # rolled: the world's down runs across the raw image
    image = np.zeros_like(frame.image)  # two 5x5 blocks: JPEG keeps their centres
    image[v_a - 2 : v_a + 3, u_a - 2 : u_a + 3] = 255
    image[v_b - 2 : v_b + 3, u_b - 2 : u_b + 3] = 128
    box = [u_b - 5, v_b - 5, u_b + 5, v_b + 5]
    detection = Detection("teddy_bear", 0.9, np.array(box, dtype=float))
    path = tmp_path / "upright.rrd"
    with Recorder.to_file(path) as recorder:
        recorder.set_time(step=0, sim_time=0.0)
        log_frame(recorder, dataclasses.replace(frame, image=image), [detection])
    (upright,) = logged_images(path, upright_path("spot_left", "image"))
    v_a2, u_a2 = np.argwhere(upright > 200).mean(axis=0)
    v_b2, u_b2 = np.argwhere(np.abs(upright.astype(int) - 128) < 20).mean(axis=0)
    assert v_b2 - v_a2 > abs(u_b2 - u_a2)  # upright: the point below is drawn below
    errors = [
        np.abs(np.rot90(image, k).astype(int) - upright).mean()
        if np.rot90(image, k).shape == upright.shape
        else np.inf
        for k in range(4)
    ]
    assert int(np.argmin(errors)) in (1, 3)  # a quarter turn either way: the mounting roll
    assert min(errors) < 1.0  # grey levels, as JPEG keeps them
    boxes = logged_boxes(path, upright_path("spot_left", "detections"))
    x0, y0, x1, y1 = boxes[0]
    assert x0 <= u_b2 < x1 and y0 <= v_b2 < y1


def logged(path: Path, entity: str, column: str) -> list[tuple[float, list]]:
    """(sim time, value) of every temporal row of one column at an entity, in time order."""
    rows: list[tuple[float, list]] = []
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        names = batch.schema.names
        if chunk.entity_path.lstrip("/") == entity and column in names and "sim_time" in names:
            seconds = batch.column("sim_time").cast("int64").to_numpy() / 1e9
            rows += zip(seconds.tolist(), batch.column(column).to_pylist(), strict=True)
    return sorted(rows, key=lambda row: row[0])


def logged_images(path: Path, entity: str) -> list[np.ndarray]:
    """Every (JPEG-encoded) image logged at an entity, decoded."""
    blobs = [np.frombuffer(bytes(blob[0]), np.uint8) for _, blob in logged(path, entity, BLOB)]
    return [cv2.imdecode(blob, cv2.IMREAD_UNCHANGED) for blob in blobs]


def logged_boxes(path: Path, entity: str) -> np.ndarray:
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        if chunk.entity_path.lstrip("/") == entity and "Boxes2D:half_sizes" in batch.schema.names:
            half = np.array(batch.column("Boxes2D:half_sizes").to_pylist()[-1])
            centres = np.array(batch.column("Boxes2D:centers").to_pylist()[-1])
            return np.hstack([centres - half, centres + half])
    raise AssertionError(f"no boxes at {entity}")
