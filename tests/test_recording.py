"""A grasp-dynamic recording as a user opens it: every view of its blueprint shows data, every
camera keeps its rate to the end, the plots cover the run, Spot's images stand upright, and
recording a run changes nothing in it."""

from __future__ import annotations

import dataclasses
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

from spotgrasp.config import load_scene
from spotgrasp.inprocess.runs import run_dynamic_grasp
from spotgrasp.perception.types import Detection
from spotgrasp.record import PLOTS, Recorder, metric_path, recorded_entity_paths, upright_path
from spotgrasp.sim.cameras import CAMERA_NAMES, CAMERAS
from spotgrasp.sim.world import World
from spotgrasp.tasks.perceive import TrainedDetectors
from spotgrasp.tasks.run_log import log_frame

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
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
def test_every_camera_keeps_its_rate_to_the_end_of_the_run(runs):
    """The strategy stops looking to go down, close and lift: the recording must not."""
    path = runs[2]
    times = sim_times(path)
    end = max(max(t) for t in times.values())
    scene = noisy_exact_scene()
    for camera in CAMERA_NAMES:
        rate = getattr(scene.cameras, camera)
        images = [f"world/cameras/{camera}/image"]
        images += [upright_path(camera, "image")] if CAMERAS[camera].rolled else []
        for image in images:
            last_second = [t for t in times[image] if t > end - 1.0]
            assert len(last_second) >= rate - 1, (image, last_second)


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
    image = np.zeros_like(frame.image)
    image[v_a, u_a], image[v_b, u_b] = 255, 128
    box = [u_b - 5, v_b - 5, u_b + 5, v_b + 5]
    detection = Detection("teddy_bear", 0.9, np.array(box, dtype=float))
    path = tmp_path / "upright.rrd"
    with Recorder.to_file(path) as recorder:
        recorder.set_time(step=0, sim_time=0.0)
        log_frame(recorder, dataclasses.replace(frame, image=image), [detection])
    upright = logged_image(path, upright_path("spot_left", "image"))
    (v_a2,), (u_a2,) = np.nonzero(upright == 255)
    (v_b2,), (u_b2,) = np.nonzero(upright == 128)
    assert v_b2 - v_a2 > abs(u_b2 - u_a2)  # upright: the point below is drawn below
    turns = next(k for k in range(4) if np.array_equal(np.rot90(image, k), upright))
    assert turns in (1, 3)  # a quarter turn, one way or the other: the mounting roll
    boxes = logged_boxes(path, upright_path("spot_left", "detections"))
    x0, y0, x1, y1 = boxes[0]
    assert x0 <= u_b2 < x1 and y0 <= v_b2 < y1


def logged_image(path: Path, entity: str) -> np.ndarray:
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        if chunk.entity_path.lstrip("/") == entity and "Image:buffer" in batch.schema.names:
            buffer = np.asarray(batch.column("Image:buffer").to_pylist()[-1][0], dtype=np.uint8)
            image_format = batch.column("Image:format").to_pylist()[-1][0]
            return buffer.reshape(image_format["height"], image_format["width"])
    raise AssertionError(f"no image at {entity}")


def logged_boxes(path: Path, entity: str) -> np.ndarray:
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        if chunk.entity_path.lstrip("/") == entity and "Boxes2D:half_sizes" in batch.schema.names:
            half = np.array(batch.column("Boxes2D:half_sizes").to_pylist()[-1])
            centres = np.array(batch.column("Boxes2D:centers").to_pylist()[-1])
            return np.hstack([centres - half, centres + half])
    raise AssertionError(f"no boxes at {entity}")
