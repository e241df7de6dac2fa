"""Scene configuration: shipped files load, bad input gives one-line errors that name the key."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import pydantic
import pytest
import yaml

from spotgrasp.config import (
    MIN_BODY_CLEARANCE,
    MIN_OBJECT_SPACING,
    OBJECT_CLASSES,
    ConfigError,
    SceneConfig,
    SceneObject,
    dump_scene,
    load_scene,
    parse_scene,
)

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
SCENE_FILES = sorted(CONFIGS.glob("*.yaml"))

MINIMAL: dict[str, Any] = {
    "name": "t",
    "objects": [
        {"name": "bear", "class": "teddy_bear", "x": 3.0, "y": 0.3},
        {"name": "duck1", "class": "duck", "x": 2.0, "y": -1.0},
    ],
    "target": "bear",
}


def with_change(path: str, value: Any) -> dict[str, Any]:
    """MINIMAL with one key set, `path` like 'objects.1.yawn' or 'noise.depth'."""
    data = copy.deepcopy(MINIMAL)
    *parents, last = [int(p) if p.isdigit() else p for p in path.split(".")]
    node: Any = data
    for key in parents:
        node = node.setdefault(key, {}) if isinstance(key, str) else node[key]
    node[last] = value
    return data


def write(tmp_path: Path, data: Any, name: str = "scene.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


@pytest.mark.parametrize("path", SCENE_FILES, ids=lambda p: p.name)
def test_shipped_scene_loads_and_is_laid_out_clear(path: Path) -> None:
    scene = load_scene(path)
    assert scene.target_object.object_class == "teddy_bear"
    base = scene.robot.base
    for i, a in enumerate(scene.objects):
        assert math.dist((a.x, a.y), (base.x, base.y)) >= MIN_BODY_CLEARANCE, a.name
        for b in scene.objects[i + 1 :]:
            assert math.dist((a.x, a.y), (b.x, b.y)) >= MIN_OBJECT_SPACING, (a.name, b.name)


def test_all_expected_scenes_ship() -> None:
    names = {p.stem for p in SCENE_FILES}
    assert {"scene", "near_teddy", "far_teddy", "clutter", "spot_camera_teddy"} <= names


def test_default_scene_matches_the_brief() -> None:
    scene = load_scene(CONFIGS / "scene.yaml")
    bear = scene.target_object
    assert (bear.name, bear.object_class) == ("bear", "teddy_bear")
    assert 2.5 <= math.hypot(bear.x, bear.y) <= 3.5
    assert {o.object_class for o in scene.objects} >= {"duck", "mug", "box"}
    assert (scene.noise.base_tracking, scene.noise.depth) == ("seed", "realistic")
    assert scene.robot.arm == "look"


def test_defaults_fill_optional_keys() -> None:
    scene = parse_scene(MINIMAL)
    assert scene.seed == 0 and scene.robot.arm == "look"
    assert scene.sim.timestep == pytest.approx(1 / 240)
    assert scene.objects[0].scale == 1.0 and scene.objects[0].yaw == 0.0
    assert set(OBJECT_CLASSES) == {"teddy_bear", "duck", "mug", "box"}


def test_typo_key_in_object_names_its_path(tmp_path: Path) -> None:
    path = write(tmp_path, with_change("objects.1.yawn", 0.3), "bad.yaml")
    with pytest.raises(ConfigError) as info:
        load_scene(path)
    assert str(info.value) == f"{path}: objects[1].yawn: unknown key"


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        ("noise.depth", "loud", "noise.depth: must be one of 'none', 'realistic' (got 'loud')"),
        ("noise.swya", 1.0, "noise.swya: unknown key"),
        ("noise.sway", -0.5, "noise.sway: must be >= 0"),
        ("noise.tracking_scale", "big", "noise.tracking_scale: must be a number"),
        ("objects.0.class", "cat", "objects[0].class: must be one of 'teddy_bear', 'duck'"),
        ("robot.arm", [0.0, 1.0, 2.0], "robot.arm: expected 'look', 'home' or 7 joint angles"),
        ("robot.arm", "lok", "robot.arm: expected 'look', 'home' or 7 joint angles"),
        ("robot.arm", [0.0] * 8, "robot.arm: expected 'look', 'home' or 7 joint angles"),
        ("objects.1.scale", -1.0, "objects[1].scale: must be > 0"),
        ("objects.1.scale", 3.5, "objects[1].scale: must be <= 3"),
        ("objects.1.name", "bear", "objects[1].name: duplicate name 'bear'"),
        ("objects.1.name", "my duck", "objects[1].name: must be letters"),
        ("target", "bar", "target: no object named 'bar' (objects: bear, duck1)"),
        ("seed", 1.5, "seed: must be an integer"),
        ("seed", "7", "seed: must be an integer"),
        ("seed", -1, "seed: must be >= 0"),
        ("objects.0.x", True, "objects[0].x: must be a number"),
        ("objects", [], "objects: must list at least one object"),
        ("robot", 5, "robot: must be a mapping"),
        ("cameras.wrist", -2.0, "cameras.wrist: must be >= 0"),
        ("floor.color", [0.5, 0.5], "floor.color: too few items"),
        ("floor.color", [0.5, 2.0, 0.5], "floor.color[1]: must be <= 1"),
        ("light.direction", [0, 0, 0], "light.direction: must not be the zero vector"),
        ("sim.timestep", 0.1, "sim.timestep: must be <= 0.01"),
        ("sim.renderer", "opengl", "sim.renderer: must be one of 'auto', 'egl', 'tiny'"),
        ("robot.base.yaw", float("nan"), "robot.base.yaw: must be a finite number"),
        ("compute.profile", "fast", "compute.profile: must be one of 'onboard', 'none', 'meas"),
        ("compute.profil", "none", "compute.profil: unknown key"),
        ("compute.scale", -1.0, "compute.scale: must be >= 0"),
        ("compute.scale", "2x", "compute.scale: must be a number"),
        ("compute", "onboard", "compute: must be a mapping"),
    ],
)
def test_bad_value_gives_one_line_error_naming_the_path(path: str, value: Any, message: str):
    with pytest.raises(ConfigError) as info:
        parse_scene(with_change(path, value), source="s.yaml")
    text = str(info.value)
    assert text.startswith(f"s.yaml: {message}")
    assert "\n" not in text


def test_field_name_is_not_a_yaml_key() -> None:
    """The file says `class`; the Python name `object_class` is an unknown key there."""
    data = copy.deepcopy(MINIMAL)
    data["objects"][1] = {"name": "duck1", "object_class": "duck", "x": 2.0, "y": -1.0}
    with pytest.raises(ConfigError, match=r"^<scene>: objects\[1\]\.object_class: unknown key"):
        parse_scene(data)


def test_several_errors_report_the_first_and_count_the_rest() -> None:
    data = with_change("objects.1.yawn", 0.3)
    data["noise"] = {"depth": "loud"}
    with pytest.raises(ConfigError, match=r"objects\[1\]\.yawn: unknown key \(and 1 more\)$"):
        parse_scene(data)


def test_missing_required_key() -> None:
    data = copy.deepcopy(MINIMAL)
    del data["target"]
    with pytest.raises(ConfigError, match=r"^<scene>: target: missing required key$"):
        parse_scene(data)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("name: a\nobjects: [\n  {name: bear\n", r"invalid YAML at line \d+"),
        ("name: a\n  bad: indent\n", r"invalid YAML at line 2"),
        ("name: a\nname: b\n", r"invalid YAML at line 2.*duplicate key 'name'"),
        ("- just\n- a list\n", r"top level must be a mapping of scene keys \(got list\)"),
        ("", r"top level must be a mapping of scene keys \(got nothing\)"),
    ],
    ids=["unclosed", "indent", "duplicate", "list", "empty"],
)
def test_unreadable_yaml_names_file_and_line(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "broken.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_scene(path)
    assert str(info.value).startswith(f"{path}: ")
    assert "\n" not in str(info.value)
    assert info.match(message)


def test_missing_file_and_directory(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"nope\.yaml: no such file$"):
        load_scene(tmp_path / "nope.yaml")
    with pytest.raises(ConfigError, match=r": is a directory"):
        load_scene(tmp_path)


@pytest.mark.parametrize("path", SCENE_FILES, ids=lambda p: p.name)
def test_dump_round_trips_through_yaml(tmp_path: Path, path: Path) -> None:
    scene = load_scene(path)
    assert parse_scene(dump_scene(scene)) == scene
    assert load_scene(write(tmp_path, dump_scene(scene))) == scene


def test_round_trip_keeps_joint_angles_and_alias() -> None:
    arm = [0.0, 0.65, 0.0, 1.89, 0.0, 0.6, -1.5708]
    scene = parse_scene(with_change("robot.arm", arm))
    assert scene.robot.arm == tuple(arm)
    data = dump_scene(scene)
    assert data["objects"][0]["class"] == "teddy_bear" and "object_class" not in data["objects"][0]
    assert parse_scene(data) == scene


def test_models_are_frozen() -> None:
    scene = parse_scene(MINIMAL)
    with pytest.raises(pydantic.ValidationError):
        scene.seed = 3  # type: ignore[misc]
    with pytest.raises(pydantic.ValidationError):
        scene.objects[0].x = 1.0  # type: ignore[misc]
    with pytest.raises(pydantic.ValidationError):
        scene.noise.depth = "realistic"  # type: ignore[misc]


def test_code_builds_models_by_field_name() -> None:
    obj = SceneObject(name="m", object_class="mug", x=1.0, y=1.0)
    scene = SceneConfig(name="code", objects=(obj,), target="m")
    assert scene.target_object is scene.objects[0]
    with pytest.raises(pydantic.ValidationError):
        SceneConfig(name="code", objects=(obj,), target="bear")
