"""The Rerun recorder: the one module that imports rerun and knows every entity path.

Timelines `step` (sequence) and `sim_time` (duration, s); the entity tree of DESIGN.md §3.4 under
`world/` (robot links and objects posed in the odom frame, cameras, estimates, plan), plots under
`metrics/`, the run's description at `run/metadata`. Static context is logged once.

A file recording is written to `<stem>.partial<suffix>` beside the target and renamed onto it by
`close()`. A run that ends in an exception keeps that partial file (a complete .rrd of everything
logged until the failure, for post-mortems) and leaves an existing file at the target untouched.
"""

from __future__ import annotations

import functools
import logging
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Concatenate, Literal, ParamSpec

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import RrdReader
from scipy.spatial.transform import Rotation

from spotgrasp.files import partial_path_for
from spotgrasp.geometry import Intrinsics, Pose

log = logging.getLogger(__name__)

WORLD = "world"
ROBOT = f"{WORLD}/robot"
OBJECTS = f"{WORLD}/objects"
CAMERAS = f"{WORLD}/cameras"
ESTIMATES = f"{WORLD}/estimates"
BASE_GOAL = f"{WORLD}/plan/base_goal"
EE_PATH = f"{WORLD}/plan/ee_path"
GRASP = f"{WORLD}/plan/grasp"
METRICS = "metrics"
METADATA = "run/metadata"
STEP_TIMELINE = "step"
SIM_TIME_TIMELINE = "sim_time"

# The depth sensor's pose is given in the frame of `world/cameras` (identity to the world), not
# under the colour pinhole: Rerun cannot display a pinhole nested below another pinhole.
_DEPTH_PARENT_FRAME = f"tf#/{CAMERAS}"
_DEPTH_MM_PER_M = 1000.0  # depth images are 16-bit millimetres (FACTS.md §1, §2)
_FRUSTUM_DISTANCE_M = 0.15  # drawn image-plane distance: small beside a 1.1 m robot
_PRE_GRASP_M = 0.15  # approach arrow length = the report's pre-grasp offset (FACTS.md §5)
_VIEWER_PORT = 9876  # Rerun's default gRPC port
_ACCEPTED_RGB, _REJECTED_RGB = (40, 200, 40), (220, 40, 40)  # a measurement fused or gated out
_SIZE_LENGTHS = {"box": 3, "sphere": 1, "cylinder": 2, "capsule": 2, "mesh": 3}


def robot_link_path(link: str) -> str:
    return f"{ROBOT}/{link}"


def object_path(name: str) -> str:
    return f"{OBJECTS}/{name}"


def camera_path(camera: str, part: Literal["", "image", "depth", "detections"] = "") -> str:
    """`world/cameras/<camera>` or one of its `image`, `depth`, `detections` children."""
    return f"{CAMERAS}/{camera}/{part}" if part else f"{CAMERAS}/{camera}"


def measurement_path(name: str, camera: str) -> str:
    """`world/estimates/<name>/measurements/<camera>`: that camera's ray and points."""
    return f"{ESTIMATES}/{name}/measurements/{camera}"


@dataclass(frozen=True)
class Shape:
    """One piece of visual geometry of a link or object, in that body's frame.

    size: half-extents (box), (radius,) (sphere), (radius, length) (cylinder/capsule, along local
    z, centred on local_pose), scale xyz (mesh). color: rgba in 0-1.
    """

    kind: Literal["box", "sphere", "cylinder", "capsule", "mesh"]
    size: tuple[float, ...]
    local_pose: Pose
    color: tuple[float, float, float, float] = (0.7, 0.7, 0.7, 1.0)
    mesh_path: str | None = None

    def __post_init__(self) -> None:
        if len(self.size) != (n := _SIZE_LENGTHS[self.kind]):
            raise ValueError(f"a {self.kind} size has {n} numbers, not {self.size}")
        if (self.kind == "mesh") != (self.mesh_path is not None):
            raise ValueError("mesh_path is given for, and only for, a mesh shape")


_P = ParamSpec("_P")


def _when_recording(
    method: Callable[Concatenate[Recorder, _P], None],
) -> Callable[Concatenate[Recorder, _P], None]:
    """Skip the method (before building any archetype) when the recorder is disabled or closed."""

    @functools.wraps(method)
    def wrapper(self: Recorder, *args: _P.args, **kwargs: _P.kwargs) -> None:
        if self._stream is not None:
            method(self, *args, **kwargs)

    return wrapper


def _transform(pose: Pose, **kwargs: object) -> rr.Transform3D:
    return rr.Transform3D(translation=pose.position, quaternion=pose.quaternion, **kwargs)


def _pinhole(intrinsics: Intrinsics, **kwargs: object) -> rr.Pinhole:
    return rr.Pinhole(
        image_from_camera=intrinsics.matrix,
        resolution=[intrinsics.width, intrinsics.height],
        camera_xyz=rr.ViewCoordinates.RDF,  # optical frame: x right, y down, z forward
        image_plane_distance=_FRUSTUM_DISTANCE_M,
        **kwargs,
    )


def _primitives(shapes: Sequence[Shape]) -> rr.AsComponents:
    """One batched archetype for shapes of one primitive kind, placed by their local poses."""
    kind = shapes[0].kind
    centres = np.array([s.local_pose.position for s in shapes])
    quats = np.array([s.local_pose.quaternion for s in shapes])
    style = {"quaternions": quats, "colors": [s.color for s in shapes], "fill_mode": "solid"}
    sizes = np.array([s.size for s in shapes], dtype=float)
    if kind == "box":
        return rr.Boxes3D(half_sizes=sizes, centers=centres, **style)
    if kind == "sphere":
        return rr.Ellipsoids3D(radii=sizes[:, 0], centers=centres, **style)
    radii, lengths = sizes[:, 0], sizes[:, 1]
    if kind == "cylinder":
        return rr.Cylinders3D(radii=radii, lengths=lengths, centers=centres, **style)
    # Rerun's capsule starts at its translation and runs along +z; ours is centred.
    starts = centres - Rotation.from_quat(quats).apply([0.0, 0.0, 1.0]) * lengths[:, None] / 2
    return rr.Capsules3D(radii=radii, lengths=lengths, translations=starts, **style)


class Recorder:
    """Logs a run to one `rerun.RecordingStream`; a disabled recorder does nothing."""

    def __init__(self, stream: rr.RecordingStream | None, path: Path | None = None) -> None:
        self._stream = stream
        self._path = path
        self._pinholes: dict[str, tuple[Intrinsics, Intrinsics]] = {}
        if stream is not None:
            stream.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)

    @classmethod
    def to_file(
        cls,
        path: str | os.PathLike[str],
        *,
        application_id: str = "spotgrasp",
        spawn: bool = False,
        recording_name: str | None = None,
    ) -> Recorder:
        """Record to `path` (via a partial file renamed on close); optionally also to a viewer."""
        target = Path(path)
        target.parent.mkdir(parents=True, exist_ok=True)
        stream = rr.RecordingStream(application_id)
        if not stream.is_enabled():  # RERUN=off in the environment wins
            log.warning("RERUN=off: not recording to %s", target)
            return cls.disabled()
        partial = partial_path_for(target)
        if spawn:
            stream.spawn(port=_VIEWER_PORT, connect=False)
            url = f"rerun+http://127.0.0.1:{_VIEWER_PORT}/proxy"
            stream.set_sinks(rr.FileSink(partial), rr.GrpcSink(url))
        else:
            stream.save(partial)
        if recording_name is not None:
            stream.send_recording_name(recording_name)
        return cls(stream, target)

    @classmethod
    def disabled(cls) -> Recorder:
        """A recorder whose methods return at once."""
        return cls(None)

    @property
    def path(self) -> Path | None:
        """The target .rrd file, or None when disabled."""
        return self._path

    @property
    def enabled(self) -> bool:
        """Whether logging does anything, so callers can skip gathering what they would log."""
        return self._stream is not None

    def close(self, *, failed: bool = False) -> None:
        """Flush and finish the file; idempotent. A failed run keeps only its partial file."""
        stream, self._stream = self._stream, None
        if stream is None or self._path is None:
            return
        try:
            stream.flush()
        except Exception as err:  # a viewer that went away (spawn=True) must not lose the file
            log.warning("rerun flush: %s", err)
        stream.disconnect()  # closes the file sink and writes the .rrd footer
        partial = partial_path_for(self._path)
        if failed:
            log.warning("run failed: recording kept as %s, %s untouched", partial, self._path)
        else:
            partial.replace(self._path)

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, *_: object) -> None:
        self.close(failed=exc_type is not None)

    def _log(self, entity: str, *archetypes: rr.AsComponents, static: bool = False) -> None:
        assert self._stream is not None  # guaranteed by @_when_recording
        self._stream.log(entity, *archetypes, static=static)

    @_when_recording
    def set_time(self, *, step: int, sim_time: float) -> None:
        """Set the current time on both timelines (sim_time in seconds)."""
        assert self._stream is not None
        self._stream.set_time(STEP_TIMELINE, sequence=step)
        self._stream.set_time(SIM_TIME_TIMELINE, duration=sim_time)

    @_when_recording
    def log_metadata(self, info: Mapping[str, str | float | int | bool]) -> None:
        """Static run description: renderer, scene, seed, commit, ..."""
        rows = "\n".join(f"| {key} | {value} |" for key, value in info.items())
        text = f"| key | value |\n|---|---|\n{rows}\n"
        self._log(METADATA, rr.TextDocument(text, media_type="text/markdown"), static=True)

    @_when_recording
    def log_link_geometry(self, link: str, shapes: Sequence[Shape]) -> None:
        """Static geometry of a robot link (the base is link "base")."""
        self._log_shapes(robot_link_path(link), shapes)

    @_when_recording
    def log_object_geometry(self, name: str, shapes: Sequence[Shape]) -> None:
        """Static geometry of a scene object."""
        self._log_shapes(object_path(name), shapes)

    def _log_shapes(self, entity: str, shapes: Sequence[Shape]) -> None:
        groups = [
            [s for s in shapes if s.kind == k] for k in ("box", "sphere", "cylinder", "capsule")
        ]
        primitives = [_primitives(group) for group in groups if group]
        if primitives:
            self._log(entity, *primitives, static=True)
        for i, mesh in enumerate(s for s in shapes if s.kind == "mesh"):
            self._log(
                f"{entity}/mesh_{i}",
                _transform(mesh.local_pose, scale=mesh.size),
                rr.Asset3D(path=mesh.mesh_path, albedo_factor=mesh.color),
                static=True,
            )

    @_when_recording
    def log_link_poses(self, poses: Mapping[str, Pose]) -> None:
        """Each link's pose in the odom (world) frame; links are siblings under world/robot."""
        for link, pose in poses.items():
            self._log(robot_link_path(link), _transform(pose))

    @_when_recording
    def log_object_poses(self, poses: Mapping[str, Pose]) -> None:
        """True object poses in the world frame."""
        for name, pose in poses.items():
            self._log(object_path(name), _transform(pose))

    @_when_recording
    def log_camera(
        self,
        camera: str,
        *,
        intrinsics: Intrinsics,
        pose: Pose,
        image: np.ndarray | None = None,
        depth_mm: np.ndarray | None = None,
        depth_intrinsics: Intrinsics | None = None,
        depth_pose: Pose | None = None,
    ) -> None:
        """One camera frame: world poses of the colour and depth optical frames and their images.

        Depth defaults to the colour intrinsics and pose (i.e. already registered to colour).
        Intrinsics are logged static, again only if they change.
        """
        depth_intrinsics = depth_intrinsics or intrinsics
        entity, depth_entity = camera_path(camera), camera_path(camera, "depth")
        if self._pinholes.get(camera) != (intrinsics, depth_intrinsics):
            self._pinholes[camera] = (intrinsics, depth_intrinsics)
            self._log(entity, _pinhole(intrinsics), static=True)
            pinhole = _pinhole(depth_intrinsics, parent_frame=_DEPTH_PARENT_FRAME)
            self._log(depth_entity, pinhole, static=True)
        self._log(entity, _transform(pose))
        self._log(depth_entity, _transform(depth_pose or pose, parent_frame=_DEPTH_PARENT_FRAME))
        if image is not None:
            self._log(camera_path(camera, "image"), rr.Image(image))
        if depth_mm is not None:
            self._log(depth_entity, rr.DepthImage(depth_mm, meter=_DEPTH_MM_PER_M))

    @_when_recording
    def log_detections(
        self,
        camera: str,
        *,
        boxes_xyxy: np.ndarray,
        labels: Sequence[str],
        scores: Sequence[float] | None = None,
    ) -> None:
        """Detector output in the camera's colour pixels; an empty batch clears the last one."""
        if scores is not None:
            labels = [f"{label} {score:.2f}" for label, score in zip(labels, scores, strict=True)]
        boxes = np.asarray(boxes_xyxy, dtype=float).reshape(-1, 4)
        self._log(
            camera_path(camera, "detections"),
            rr.Boxes2D(array=boxes, array_format=rr.Box2DFormat.XYXY, labels=list(labels)),
        )

    @_when_recording
    def log_estimate(
        self, name: str, *, position: np.ndarray, covariance: np.ndarray | None = None
    ) -> None:
        """An object's estimated position in odom, with its 2-sigma ellipsoid if given."""
        point = rr.Points3D([np.asarray(position, dtype=float)], radii=0.02, labels=[name])
        if covariance is None:
            self._log(f"{ESTIMATES}/{name}", point, rr.Ellipsoids3D.cleared())
            return
        variances, axes = np.linalg.eigh(np.asarray(covariance, dtype=float))
        if np.linalg.det(axes) < 0:
            axes[:, 0] = -axes[:, 0]  # a proper rotation
        half_sizes = [2.0 * np.sqrt(np.clip(variances, 0.0, None))]  # 2 sigma
        quaternions = [Rotation.from_matrix(axes).as_quat()]
        ellipsoid = rr.Ellipsoids3D(
            half_sizes=half_sizes, centers=[position], quaternions=quaternions
        )
        self._log(f"{ESTIMATES}/{name}", point, ellipsoid)

    @_when_recording
    def log_measurement(
        self,
        name: str,
        *,
        camera: str,
        origin: np.ndarray,
        position: np.ndarray,
        points: np.ndarray | None = None,
        accepted: bool = True,
    ) -> None:
        """One camera's measurement of an object: the viewing ray from the sensor to the measured
        centre and the object's depth points (odom), green if fused, red if the gate rejected it."""
        entity = measurement_path(name, camera)
        color = _ACCEPTED_RGB if accepted else _REJECTED_RGB
        ray = np.array([origin, position], dtype=float)
        self._log(f"{entity}/ray", rr.LineStrips3D([ray], radii=0.003, colors=[color]))
        if points is None or len(points) == 0:
            self._log(f"{entity}/points", rr.Points3D.cleared())
        else:
            cloud = rr.Points3D(np.asarray(points, dtype=float), radii=0.004, colors=[color])
            self._log(f"{entity}/points", cloud)

    @_when_recording
    def log_base_goal(self, pose: Pose) -> None:
        """Where Spot's body is commanded to stop (odom frame); the arrow shows its heading."""
        arrow = rr.Arrows3D(origins=[[0.0, 0.0, 0.0]], vectors=[[0.5, 0.0, 0.0]])
        self._log(BASE_GOAL, _transform(pose), rr.TransformAxes3D(0.3), arrow)

    @_when_recording
    def log_ee_path(self, points: np.ndarray) -> None:
        """The planned end-effector path (N×3, odom frame)."""
        self._log(EE_PATH, rr.LineStrips3D([np.asarray(points, dtype=float)], radii=0.005))

    @_when_recording
    def log_grasp(self, pose: Pose) -> None:
        """The chosen grasp (tool frame in odom); the arrow is the approach along tool +z."""
        arrow = rr.Arrows3D(origins=[[0.0, 0.0, -_PRE_GRASP_M]], vectors=[[0.0, 0.0, _PRE_GRASP_M]])
        self._log(GRASP, _transform(pose), rr.TransformAxes3D(0.1), arrow)

    @_when_recording
    def log_scalar(self, name: str, value: float) -> None:
        """One sample of a plotted metric, e.g. base speed."""
        self._log(f"{METRICS}/{name}", rr.Scalars(float(value)))

    @_when_recording
    def send_blueprint(self, cameras: Sequence[str]) -> None:
        """Layout: the 3D world (with metric plots) beside each camera's image and depth."""
        image_only = ["+ $origin/**", "- $origin/depth/**"]  # detections drawn over the image
        camera_rows = [
            rrb.Horizontal(
                rrb.Spatial2DView(origin=camera_path(c), contents=image_only, name=f"{c} image"),
                rrb.Spatial2DView(origin=camera_path(c, "depth"), name=f"{c} depth"),
            )
            for c in cameras
        ]
        world = rrb.Vertical(
            rrb.Spatial3DView(origin=WORLD, name="world"),
            rrb.TimeSeriesView(origin=METRICS, name="metrics"),
            row_shares=[4, 1],
        )
        layout = rrb.Horizontal(world, rrb.Vertical(*camera_rows), column_shares=[3, 2])
        assert self._stream is not None
        self._stream.send_blueprint(rrb.Blueprint(layout))


def recorded_entity_paths(path: str | os.PathLike[str]) -> set[str]:
    """Entity paths (without the leading '/') that hold data in a finished .rrd file."""
    schema = RrdReader(path).store().schema()
    return {entity.lstrip("/") for entity in schema.entity_paths()}


def recorded_timelines(path: str | os.PathLike[str]) -> set[str]:
    """Names of the timelines in a finished .rrd file (Rerun adds its own `log_time`)."""
    return {column.name for column in RrdReader(path).store().schema().index_columns()}
