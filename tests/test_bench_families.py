"""The benchmark's scene families: the standard family stays as it was drawn (earlier tables stay
comparable), the wide and moving families keep to their ranges, and the report counts its
categories right."""

from __future__ import annotations

import functools
import hashlib
import json
import math

import numpy as np
import pytest

from spotgrasp.bench import dynamic
from spotgrasp.bench.categories import category_breakdown, category_table, scene_categories
from spotgrasp.bench.dynamic import bench_dynamic, dynamic_table
from spotgrasp.bench.moving import SPOT_CLEARANCE, moving_scene
from spotgrasp.bench.standard import OBJECT_SPACING, random_scene
from spotgrasp.bench.wide import (
    BEAR_SCALE,
    START_CLEARANCE,
    TARGET_BEARING,
    TARGET_RANGE,
    wide_scene,
)
from spotgrasp.config import FloorConfig, LightConfig, dump_scene, parse_scene
from spotgrasp.executors import JobResult, ResumeMismatch
from spotgrasp.geometry import SE2, segment_distance
from spotgrasp.perception.datasets import synth_looks as synth
from spotgrasp.perception.datasets.synth_looks import UNSEEN_FLOORS, UNSEEN_LIGHTS
from spotgrasp.provenance import machine_info

# sha256 of json.dumps(dump_scene(random_scene(seed, index)), sort_keys=True), computed on main
# at 374bc36 before the wide family was added, and again when noise.odometry_drift, faults and
# objects' motion came in (without those keys the scenes give 374bc36's digests: the same
# draws). A change to the standard family's drawing fails this; so does a new scene key with a
# default (then recompute, and say why in the commit).
STANDARD_DIGESTS = {
    (0, 0): "29309782c170b836e37e9401e0b9cbf368175720eef21c21f06531fea70fdf38",
    (0, 1): "6a2b473e0ed8c5bae823cf31fec927165e12a999a28d9a6203dc2961a8169904",
    (0, 2): "4d4e91721c811241b9e10038c718be0710a705031482f42f73c11fadcf0647f3",
    (20261219, 7): "73251efc8a731839946b2cd1d406029b411423f113ef2d0eb7aae262e57a6bcc",
}


def _digest(scene) -> str:
    return hashlib.sha256(json.dumps(dump_scene(scene), sort_keys=True).encode()).hexdigest()


@pytest.mark.parametrize("seed, index", sorted(STANDARD_DIGESTS))
def test_standard_scenes_are_drawn_as_before(seed, index):
    assert _digest(random_scene(seed, index)) == STANDARD_DIGESTS[(seed, index)]


WIDE_SCENES = [wide_scene(3, i) for i in range(200)]


def _bear_polar(scene) -> tuple[float, float]:
    bear = scene.target_object
    return math.hypot(bear.x, bear.y), math.atan2(bear.y, bear.x)


MOVING_SCENES = [moving_scene(5, i) for i in range(100)]


def test_moving_scenes_are_the_standard_ones_with_the_bear_carried_in_range():
    for index, scene in enumerate(MOVING_SCENES):
        standard = random_scene(5, index)
        bear, still = scene.target_object, standard.target_object
        assert (bear.x, bear.y, bear.yaw) == (still.x, still.y, still.yaw)
        motion = bear.motion
        assert 0.05 <= math.hypot(*motion.velocity) <= 0.4
        assert 0.0 <= motion.start_s <= 3.0 and 1.0 <= motion.duration_s <= 5.0
        start = np.array([bear.x, bear.y])
        end = start + np.array(motion.velocity) * motion.duration_s
        assert segment_distance(np.zeros(2), start, end) >= SPOT_CLEARANCE - 1e-9
        others = [o for o in scene.objects if o is not bear]
        assert {o.name for o in others} <= {o.name for o in standard.objects}
        for other in others:
            point = np.array([other.x, other.y])
            assert segment_distance(point, start, end) >= OBJECT_SPACING
    headings = [math.atan2(*s.target_object.motion.velocity[::-1]) for s in MOVING_SCENES]
    assert np.histogram(headings, bins=4, range=(-math.pi, math.pi))[0].min() > 10  # any way


def test_the_bears_speed_is_a_category_of_scene():
    assert scene_categories(random_scene(5, 0))["bear's speed"] == "< 0.05 m/s"
    speeds = {scene_categories(s)["bear's speed"] for s in MOVING_SCENES}
    assert speeds == {"0.05-0.15 m/s", "0.15-0.3 m/s", ">= 0.3 m/s"}


def test_wide_scenes_keep_to_their_ranges():
    for scene in WIDE_SCENES:
        distance, bearing = _bear_polar(scene)
        bear = scene.target_object
        assert TARGET_RANGE[0] <= distance <= TARGET_RANGE[1]
        assert abs(bearing) <= TARGET_BEARING
        assert BEAR_SCALE[0] <= bear.scale <= BEAR_SCALE[1]
        for other in scene.objects:
            if other is not bear:
                assert math.hypot(other.x - bear.x, other.y - bear.y) >= 0.35
                assert math.hypot(other.x, other.y) >= START_CLEARANCE
        assert scene.floor in [FloorConfig(**keys) for keys in UNSEEN_FLOORS.values()]
        assert scene.light in [LightConfig(**keys) for keys in UNSEEN_LIGHTS.values()]
    distances = [_bear_polar(s)[0] for s in WIDE_SCENES]
    assert min(distances) < 1.7 and max(distances) > 5.8  # the whole range is drawn
    near = [scene_categories(s)["clutter near the bear"] == "yes" for s in WIDE_SCENES]
    assert 0.1 < np.mean(near) < 0.6


def test_a_fraction_of_wide_scenes_has_a_box_on_the_way():
    boxed = [s for s in WIDE_SCENES if any(o.name == "box_on_the_way" for o in s.objects)]
    assert 0.15 < len(boxed) / len(WIDE_SCENES) < 0.4
    assert all(scene_categories(s)["on the way"] == "yes" for s in boxed)


def test_wide_floors_and_lights_are_outside_the_training_sets():
    """In what the EGL renderer draws (floor tint, light direction): a floor with a channel
    below every training tint; a light no training direction points along (x, y in LIGHT_XY,
    z in LIGHT_Z, scaled to any length)."""
    for keys in UNSEEN_FLOORS.values():
        floor = FloorConfig(**keys)
        assert floor.texture == FloorConfig().texture and min(floor.color) < synth.FLOOR_TINT[0]
    for keys in UNSEEN_LIGHTS.values():
        x, y, z = LightConfig(**keys).direction
        assert synth.LIGHT_Z[0] * max(abs(x), abs(y)) / synth.LIGHT_XY[1] > z
        ambient = LightConfig(**keys).ambient
        assert not synth.LIGHT_AMBIENT[0] <= ambient <= synth.LIGHT_AMBIENT[1]


def test_the_bearing_bound_keeps_the_bear_in_a_look_pose_view():
    """The wide family draws no bear the strategies cannot find without turning: its centre
    is inside the wrist image of LOOK_POSE or LOOK_FAR_POSE at every range, at the bound."""
    from spotgrasp.sim.cameras import CAMERAS
    from spotgrasp.sim.robot import LOOK_FAR_POSE, LOOK_POSE
    from spotgrasp.sim.world import World

    spec = CAMERAS["wrist"]
    lens = spec.image
    scene = parse_scene({**dump_scene(WIDE_SCENES[0]), "sim": {"renderer": "tiny"}})
    with World(scene) as world:
        views = []
        for pose in (LOOK_POSE, LOOK_FAR_POSE):
            world.robot.reset_pose(SE2(0.0, 0.0, 0.0), pose)
            views.append(np.linalg.inv(world.robot.link_pose(spec.image_link).matrix))
    for distance in (1.5, 2.5, 4.0, 6.0):
        for bearing in (-TARGET_BEARING, TARGET_BEARING):
            centre = [distance * math.cos(bearing), distance * math.sin(bearing), 0.14, 1.0]
            seen = []
            for view in views:
                x, y, z = (view @ centre)[:3]
                u, v = lens.fx * x / z + lens.cx, lens.fy * y / z + lens.cy
                seen.append(z > 0 and 0 <= u <= lens.width and 0 <= v <= lens.height)
            assert any(seen), (distance, math.degrees(bearing))


def _scene(bear_xy, others=(), **keys):
    objects = [{"name": "bear", "class": "teddy_bear", "x": bear_xy[0], "y": bear_xy[1]}]
    objects += [{"name": f"o{i}", "class": k, "x": x, "y": y} for i, (k, x, y) in enumerate(others)]
    return parse_scene({"name": "s", "objects": objects, "target": "bear", **keys})


def test_the_category_table_counts_scenes_right():
    scenes = {
        0: _scene((2.0, 0.0)),
        1: _scene((4.0, 0.0), [("mug", 4.0, 0.4)]),
        2: _scene(
            (5.5, 0.0),
            [("box", 2.0, 0.1)],
            floor=UNSEEN_FLOORS["dark"],
            light=UNSEEN_LIGHTS["grazing"],
        ),
    }
    trials = [
        {"scene": 0, "strategy": "continuous", "success": True, "grasp_time_s": 7.0},
        {"scene": 1, "strategy": "continuous", "success": True, "grasp_time_s": 9.0},
        {"scene": 2, "strategy": "continuous", "success": False, "grasp_time_s": None},
    ]
    table = category_breakdown(trials, scenes, ["continuous"])
    assert table["range"]["< 2.5 m"]["continuous"] == {
        "successes": 1,
        "trials": 1,
        "grasp_time_median_s": 7.0,
    }
    assert table["clutter near the bear"]["yes"]["scenes"] == 1
    assert table["clutter near the bear"]["no"]["continuous"]["trials"] == 2
    assert table["on the way"]["yes"]["continuous"]["successes"] == 0
    assert table["on the way"]["no"]["continuous"]["grasp_time_median_s"] == 8.0
    assert {label: row["scenes"] for label, row in table["floor"].items()} == {
        "default": 2,
        "dark": 1,
    }
    assert list(table["range"]) == ["< 2.5 m", "3.5-5 m", ">= 5 m"]
    text = category_table(table, ["continuous"])
    assert "| light | grazing | 1 | 0/1 |" in text
    assert "| range | 3.5-5 m | 1 | 1/1, 9.00 s |" in text
    assert "Worst for continuous: range >= 5 m (0/1)." in text


def test_the_trials_file_and_report_record_the_family(tmp_path, monkeypatch):
    def fake_jobs(fn, jobs, **_):
        for job in jobs:
            trial = {"strategy": job[-1], "success": True, "grasp_time_s": 8.0, "failure": None}
            yield JobResult(job, {"scene": job[-2], **trial, "base_error_m": 0.1}, None, 1)

    monkeypatch.setattr(dynamic, "shipped_detectors", lambda: ({}, {"wrist": "w"}))
    monkeypatch.setattr(dynamic, "run_jobs", fake_jobs)
    trials = tmp_path / "trials.jsonl"
    run = functools.partial(bench_dynamic, scenes=2, strategies=["continuous"], trials_file=trials)
    report = run(family="wide", seed=1)
    header = json.loads(trials.read_text().splitlines()[0])["header"]
    assert header["family"] == "wide" and report["family"] == "wide"
    assert sum(r["scenes"] for r in report["categories"]["range"].values()) == 2
    assert report["scene_categories"][1] == scene_categories(wide_scene(1, 1))
    assert "`spotgrasp bench --family wide --scenes 2 --seed 1" in dynamic_table(
        {**report, **machine_info()}
    )
    with pytest.raises(ResumeMismatch):
        run(family="standard", seed=1)
