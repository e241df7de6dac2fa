"""Validated, frozen configuration models and the scene-file loader.

A scene YAML (DESIGN.md §3.2) becomes a `SceneConfig`; every later layer reads only that object,
so a typo or an out-of-range value is caught once, here, with a one-line message that names the
key path the user wrote (`objects[1].yawn: unknown key`).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from numbers import Real
from pathlib import Path
from typing import Annotated, Any, Literal, get_args

import numpy as np
import yaml
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

ARM_DOF = 7  # Kinova Gen3 joints joint_1..joint_7 (FACTS.md §1)
MAX_OBJECT_SCALE = 3.0  # x nominal size; beyond it nothing fits a 0.085 m gripper (FACTS.md §3)
MAX_TIMESTEP = 0.01  # s; coarser physics steps make finger contacts jitter and grasps slip
MAX_COMPUTE_SCALE = 10.0  # x the profile's latencies: beyond it a 5 Hz look loop is meaningless
MIN_BODY_CLEARANCE = 0.8  # m, object to Spot's body centre: the body is 1.1 x 0.5 m (FACTS.md §2)
DEFAULT_CAMERA_RATE = 5.0  # Hz: the report's localiser ran at about this rate
MIN_OBJECT_SPACING = 0.35  # m between objects: two 0.24 m bears (FACTS.md §3) do not touch
# The last two are layout rules for shipped and generated scenes, not validation rules.
PAD_FRICTION = 1.5  # the finger pads' lateral friction, as assets/spot_kinova.urdf sets it
BEAR_MASS = 0.25  # kg: a plush of the report's size (sim/objects.py's catalogue)
MAX_FRICTION = 5.0  # a Coulomb coefficient beyond this is glue, not a pad or cloth
MAX_BEAR_MASS = 2.0  # kg: 8x the plush; the 2F-85's 235 N grip is not the question beyond it
MAX_STUMBLE = 0.5  # m: a push beyond a body width is a fall, not a stumble
MAX_OBJECT_SPEED = 1.0  # m/s: Spot's own top speed (docs/robot.md)

ObjectClass = Literal["teddy_bear", "duck", "mug", "box"]
OBJECT_CLASSES: tuple[str, ...] = get_args(ObjectClass)
ArmPreset = Literal["look", "home"]
ARM_PRESETS: tuple[str, ...] = get_args(ArmPreset)
JointAngles = tuple[float, float, float, float, float, float, float]

# Object names become Rerun entity paths (`world/objects/<name>`), so keep them path-safe.
_NAME_PATTERN = re.compile(r"[A-Za-z0-9_-]+")
# The error type our cross-field validators raise; its ctx carries the sub-path of the problem.
_AT_PATH = "spotgrasp_at_path"


def _not_text(kind: str, problem: str) -> BeforeValidator:
    """Refuse booleans and strings where a number is expected.

    Pydantic's lax mode would read `scale: yes` as 1.0 and `seed: "7"` as 7; a scene file that
    says that is almost surely a mistake.
    """

    def check(value: Any) -> Any:
        if isinstance(value, bool | str):
            raise PydanticCustomError(kind, problem)
        return value

    return BeforeValidator(check)


Number = Annotated[float, _not_text("float_type", "must be a number")]
Integer = Annotated[int, _not_text("int_type", "must be an integer")]
Unit = Annotated[Number, Field(ge=0.0, le=1.0)]


class ConfigModel(BaseModel):
    """Base of all configuration models: immutable, finite numbers, unknown keys are errors."""

    model_config = ConfigDict(
        frozen=True, extra="forbid", populate_by_name=True, allow_inf_nan=False
    )


class BasePose(ConfigModel):
    """Spot's body pose in the odom frame (m, m, rad)."""

    x: Number = 0.0
    y: Number = 0.0
    yaw: Number = 0.0


class RobotConfig(ConfigModel):
    """Where Spot starts and how its arm is posed: a named preset or 7 joint angles (rad)."""

    base: BasePose = BasePose()
    arm: ArmPreset | JointAngles = "look"

    @field_validator("arm", mode="before")
    @classmethod
    def _arm_shape(cls, value: Any) -> Any:
        """Give one clear error instead of one per union member."""
        ok = (isinstance(value, str) and value in ARM_PRESETS) or (
            isinstance(value, list | tuple)
            and len(value) == ARM_DOF
            and all(isinstance(v, Real) and not isinstance(v, bool) for v in value)
        )
        if not ok:
            raise PydanticCustomError("arm_type", "expected 'look', 'home' or 7 joint angles")
        return value


class Motion(ConfigModel):
    """An object carried along the floor at `velocity` (m/s, odom frame) from `start_s` for
    `duration_s` (simulated seconds from the run's start), then left to rest. The carrier is a
    drive that lets go once the object is lifted (sim/carrier.py)."""

    velocity: tuple[Number, Number]
    start_s: Number = Field(0.0, ge=0.0)
    duration_s: Number = Field(gt=0.0)

    @field_validator("velocity")
    @classmethod
    def _walkable(cls, value: tuple[float, float]) -> tuple[float, float]:
        """Faster than Spot walks, no strategy could catch it."""
        speed = float(np.hypot(*value))
        if speed > MAX_OBJECT_SPEED:
            raise PydanticCustomError(
                "too_fast", f"must be at most {MAX_OBJECT_SPEED:g} m/s (got {speed:.2f})"
            )
        return value


class SceneObject(ConfigModel):
    """One object resting on the floor; the sim finds its height, so there is no z."""

    name: str = Field(min_length=1)
    object_class: ObjectClass = Field(alias="class")
    x: Number
    y: Number
    yaw: Number = 0.0
    scale: Number = Field(1.0, gt=0.0, le=MAX_OBJECT_SCALE)  # multiple of the class's nominal size
    motion: Motion | None = None  # carried along the floor for a while; None: it rests

    @field_validator("name")
    @classmethod
    def _path_safe(cls, value: str) -> str:
        """Names end up in entity paths and file names."""
        if not _NAME_PATTERN.fullmatch(value):
            raise PydanticCustomError(
                "name_chars", f"must be letters, digits, '_' or '-' (got {value!r})"
            )
        return value


class NoiseConfig(ConfigModel):
    """Which real-world errors to simulate (DESIGN.md §3.2), and scales on the estimates in
    them for a sensitivity sweep (docs/robot.md)."""

    base_tracking: Literal["none", "seed"] = "none"  # seed: Spot misses goals as in Table 5.4
    depth: Literal["none", "realistic"] = "none"
    sway: Number = Field(1.0, ge=0.0)  # x the gait's estimated sway amplitude; 0 = none
    tracking_scale: Number = Field(1.0, ge=0.0)  # x Table 5.4's means and spreads (with seed)
    # odometry's error per metre walked: m sideways and rad of heading (sim/odometry.py)
    odometry_drift: Number = Field(0.0, ge=0.0, le=0.1)


class CamerasConfig(ConfigModel):
    """Render rate of each camera in Hz (colour/grayscale and depth together; 0 turns it off),
    and at what size images are rendered: `consumer`, the size the detector reading them uses
    (the wrist's 1280x720 at its detector's 512x288: a third of the render time, the same
    detections), or `sensor`, the sensor's full resolution (a faithful recording)."""

    wrist: Number = Field(DEFAULT_CAMERA_RATE, ge=0.0)
    spot_left: Number = Field(DEFAULT_CAMERA_RATE, ge=0.0)
    spot_right: Number = Field(DEFAULT_CAMERA_RATE, ge=0.0)
    images: Literal["consumer", "sensor"] = "consumer"


class FloorConfig(ConfigModel):
    """Floor look: a texture (pybullet_data file name or a path; None = plain) and a colour."""

    texture: str | None = Field("checker_blue.png", min_length=1)
    color: tuple[Unit, Unit, Unit] = (0.8, 0.8, 0.8)


class LightConfig(ConfigModel):
    """The single directional light of pybullet's renderers."""

    direction: tuple[Number, Number, Number] = (0.4, 0.3, 1.0)
    ambient: Unit = 0.6
    diffuse: Unit = 0.5
    specular: Unit = 0.1
    shadows: bool = False

    @field_validator("direction")
    @classmethod
    def _nonzero(cls, value: tuple[float, float, float]) -> tuple[float, float, float]:
        """A zero vector has no direction."""
        if not any(value):
            raise PydanticCustomError("zero_vector", "must not be the zero vector")
        return value


class PhysicsConfig(ConfigModel):
    """Physical estimates that no source gives, named so that `spotgrasp bench sensitivity`
    can vary them: the finger pads' friction, the bear's mass and how it is modelled (`plush`:
    centre of mass low and towards the legs, rolling friction 0.03; `uniform`: uniform density
    over its hulls, pybullet's default rolling friction). The defaults are the modelled values."""

    pad_friction: Number = Field(PAD_FRICTION, gt=0.0, le=MAX_FRICTION)
    bear_mass: Number = Field(BEAR_MASS, gt=0.0, le=MAX_BEAR_MASS)
    bear_model: Literal["plush", "uniform"] = "plush"


class SimConfig(ConfigModel):
    """Physics step and renderer choice ('auto': EGL when it loads, else TinyRenderer)."""

    timestep: Number = Field(1.0 / 240.0, gt=0.0, le=MAX_TIMESTEP)  # s; pybullet's default
    renderer: Literal["auto", "egl", "tiny"] = "auto"


ComputeProfile = Literal["onboard", "none", "measured"]


class ComputeConfig(ConfigModel):
    """What the robot's computers charge on the simulated clock (tasks/compute.py): `onboard`
    (the robot's own computers' latencies, fixed numbers), `none` (nothing charged, for
    comparison) or `measured` (the wall time each computation took here); `scale` multiplies
    every charge, for the sensitivity sweep."""

    profile: ComputeProfile = "onboard"
    scale: Number = Field(1.0, ge=0.0, le=MAX_COMPUTE_SCALE)


CameraChoice = Literal["wrist", "spot_left", "spot_right"]  # sim/cameras.py's names


class FaultAt(ConfigModel):
    """A fault that strikes once: at `at_s` simulated seconds after the run starts, or at the
    first moment after it that the fault can strike (a command sent, Spot walking)."""

    at_s: Number = Field(ge=0.0)


class FaultWindow(FaultAt):
    """A fault that lasts `duration_s` from `at_s`."""

    duration_s: Number = Field(gt=0.0)


class FramesDropped(ConfigModel):
    """Each frame of `camera` lost with probability `rate` (from the scene's seed)."""

    camera: CameraChoice = "wrist"
    rate: Unit = 0.2


class CameraBlackout(FaultWindow):
    """`camera` delivers nothing (frames) or no depth (depth) within the window."""

    camera: CameraChoice = "wrist"


class DetectorMiss(FaultAt):
    """The detector misses the target's class in every frame exposed within bursts of
    `burst_s`, one starting every `every_s` from `at_s`."""

    burst_s: Number = Field(0.5, gt=0.0)
    every_s: Number = Field(1.5, gt=0.0)

    @model_validator(mode="after")
    def _gaps(self) -> DetectorMiss:
        """Bursts longer than their period would be one blackout."""
        if self.burst_s >= self.every_s:
            raise _at_path(".burst_s", f"must be < every_s ({self.every_s:g})")
        return self


class LatencySpike(FaultWindow):
    """Every computation charged within the window costs `factor` times as much."""

    factor: Number = Field(5.0, ge=1.0, le=MAX_COMPUTE_SCALE)


class Stumble(FaultAt):
    """Spot's body pushed `push_m` to its left over STUMBLE_TIME (sim/faults.py), the first
    time it walks after `at_s`."""

    push_m: Number = Field(0.1, gt=0.0, le=MAX_STUMBLE)


class FaultsConfig(ConfigModel):
    """What goes wrong on purpose (docs/faults.md); none by default. The first five strike the
    robot's senses and links in-process; `lease_taken` and `connection_cut` strike a Spot
    served by `serve-spot`."""

    frames_dropped: FramesDropped | None = None
    frame_blackout: CameraBlackout | None = None
    detector_miss: DetectorMiss | None = None
    depth_blackout: CameraBlackout | None = None
    command_lost: FaultAt | None = None
    latency_spike: LatencySpike | None = None
    stumble: Stumble | None = None
    lease_taken: FaultAt | None = None
    connection_cut: FaultAt | None = None


class SceneConfig(ConfigModel):
    """A whole scene: robot, objects, the target to grasp, noise, cameras, looks, physics,
    what computing costs and what goes wrong on purpose."""

    name: str
    seed: Integer = Field(0, ge=0)
    robot: RobotConfig = RobotConfig()
    objects: tuple[SceneObject, ...]
    target: str
    noise: NoiseConfig = NoiseConfig()
    cameras: CamerasConfig = CamerasConfig()
    floor: FloorConfig = FloorConfig()
    physics: PhysicsConfig = PhysicsConfig()
    light: LightConfig = LightConfig()
    sim: SimConfig = SimConfig()
    compute: ComputeConfig = ComputeConfig()
    faults: FaultsConfig = FaultsConfig()

    @field_validator("objects")
    @classmethod
    def _objects(cls, objects: tuple[SceneObject, ...]) -> tuple[SceneObject, ...]:
        """At least one object, and unique names: they identify objects in recordings and results.

        (Checked here rather than with `min_length`, which pydantic also reports, misleadingly,
        when an item fails.)
        """
        if not objects:
            raise PydanticCustomError("no_objects", "must list at least one object")
        seen: set[str] = set()
        for i, obj in enumerate(objects):
            if obj.name in seen:
                raise _at_path(f"[{i}].name", f"duplicate name {obj.name!r}")
            seen.add(obj.name)
        return objects

    @model_validator(mode="after")
    def _target_exists(self) -> SceneConfig:
        """The target must be one of the objects."""
        names = [o.name for o in self.objects]
        if self.target not in names:
            raise _at_path(
                "target", f"no object named {self.target!r} (objects: {', '.join(names)})"
            )
        return self

    @property
    def target_object(self) -> SceneObject:
        """The object to grasp."""
        return next(o for o in self.objects if o.name == self.target)


def _at_path(subpath: str, problem: str) -> PydanticCustomError:
    """An error whose path continues below the validator's own location."""
    return PydanticCustomError(_AT_PATH, "{problem}", {"subpath": subpath, "problem": problem})


class ConfigError(ValueError):
    """A configuration problem, as one line: `<source>: <path>: <problem>`."""

    def __init__(self, message: str) -> None:
        super().__init__(" ".join(message.split()))  # guarantee a single line

    @classmethod
    def from_validation(cls, error: ValidationError, source: str | None = None) -> ConfigError:
        """Report the first of pydantic's errors in the user's own key spelling."""
        # An unknown key first: a misspelt key also makes the right one "missing".
        errors = error.errors(include_url=False)
        errors.sort(key=lambda e: e["type"] != "extra_forbidden")
        first = errors[0]
        path, problem = _path_of(first), _problem_of(first)
        if first["type"] == _AT_PATH:
            path += first["ctx"]["subpath"]
        text = f"{path}: {problem}" if path else problem
        if len(errors) > 1:
            text += f" (and {len(errors) - 1} more)"
        return cls(f"{source}: {text}" if source else text)


# Union members tag pydantic's locations (`literal['look','home']`, `tuple[float, ...]`, `str`);
# they are not keys the user wrote.
_TYPE_TAGS = frozenset({"str", "int", "float", "bool", "none", "list", "tuple", "dict"})
_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_BOUNDS = dict(greater_than=">", greater_than_equal=">=", less_than="<", less_than_equal="<=")
_PROBLEMS = {
    "extra_forbidden": "unknown key",
    "missing": "missing required key",
    "finite_number": "must be a finite number",
    "string_type": "must be a string",
    "string_too_short": "must not be empty",
    **dict.fromkeys(("int_type", "int_parsing", "int_from_float"), "must be an integer"),
    **dict.fromkeys(("float_type", "float_parsing"), "must be a number"),
    **dict.fromkeys(("bool_type", "bool_parsing"), "must be true or false"),
    **dict.fromkeys(("model_type", "model_attributes_type", "dict_type"), "must be a mapping"),
    **dict.fromkeys(("tuple_type", "list_type"), "must be a list"),
}


def _path_of(error: Mapping[str, Any]) -> str:
    """`('objects', 1, 'yawn')` -> `objects[1].yawn`, without union tags."""
    loc = list(error["loc"])
    path = ""
    short_list = error["type"] == "missing" and bool(loc) and isinstance(loc[-1], int)
    if error["type"] == "invalid_key" or short_list:
        loc.pop()  # a bad key or a short list: report where it lies
    for i, part in enumerate(loc):
        user_key = error["type"] == "extra_forbidden" and i == len(loc) - 1
        if isinstance(part, int):
            path += f"[{part}]"
        elif user_key or (_KEY.fullmatch(part) and part not in _TYPE_TAGS):
            path += f".{part}" if path else part
    return path


def _problem_of(error: Mapping[str, Any]) -> str:
    """A short problem statement for one pydantic error."""
    kind, ctx, got, loc = error["type"], error.get("ctx", {}), error.get("input"), error["loc"]
    if kind == "invalid_key":
        return f"key {loc[-1]!r} must be a string"
    if kind == "missing" and loc and isinstance(loc[-1], int):
        return f"too few items (got {len(got)})"
    if kind == "literal_error":
        return f"must be one of {ctx['expected'].replace(' or ', ', ')} (got {got!r})"
    if kind in _BOUNDS:
        return f"must be {_BOUNDS[kind]} {next(iter(ctx.values()))} (got {got!r})"
    if kind == "too_long":
        return f"too many items (at most {ctx['max_length']}, got {ctx['actual_length']})"
    return _PROBLEMS.get(kind, str(error["msg"]))


class _UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader, but a key given twice is an error rather than silently replaced."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: set[Any] = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r}", key_node.start_mark
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def parse_scene(data: Mapping[str, Any], source: str = "<scene>") -> SceneConfig:
    """Validate already-parsed scene data (keys spelled as in the YAML file)."""
    if not isinstance(data, Mapping):
        kind = "nothing" if data is None else type(data).__name__
        raise ConfigError(f"{source}: top level must be a mapping of scene keys (got {kind})")
    try:
        return SceneConfig.model_validate(dict(data), by_alias=True, by_name=False)
    except ValidationError as error:
        raise ConfigError.from_validation(error, source) from None


def scene_yaml(scene: SceneConfig) -> str:
    """The scene as YAML text that `load_scene` reads back as the same scene."""
    return yaml.safe_dump(scene.model_dump(mode="json", by_alias=True), sort_keys=False)


def load_scene(path: str | Path) -> SceneConfig:
    """Read and validate a scene YAML file; every failure is a one-line `ConfigError`."""
    source = str(path)
    path = Path(path)
    if path.is_dir():
        raise ConfigError(f"{source}: is a directory, not a scene file")
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{source}: no such file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise ConfigError(f"{source}: cannot read: {error}") from None
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "unknown line"
        raise ConfigError(f"{source}: invalid YAML at {where}: {error.problem}") from None
    except yaml.YAMLError as error:
        raise ConfigError(f"{source}: invalid YAML: {error}") from None
    return parse_scene(data, source)


def dump_scene(scene: SceneConfig) -> dict[str, Any]:
    """Plain data (YAML keys, lists) that `parse_scene` turns back into an equal scene."""
    return scene.model_dump(mode="json", by_alias=True)
