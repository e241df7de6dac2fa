"""The Rerun recorder: one `rerun.RecordingStream`, written through the paths of record/paths.py.

Timelines `step` (sequence) and `sim_time` (duration, s). Static context (geometry, the run's
description, plot styles) is logged once; everything that changes is logged at the current time.

A file recording is written to `<stem>.partial<suffix>` beside the target and renamed onto it by
`close()`. A run that ends in an exception keeps that partial file (a complete .rrd of everything
logged until the failure, for post-mortems) and leaves an existing file at the target untouched.
"""

from __future__ import annotations

import functools
import logging
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Concatenate, Literal, ParamSpec

import numpy as np
import rerun as rr
from scipy.spatial.transform import Rotation

from spotgrasp.files import partial_path_for
from spotgrasp.geometry import Intrinsics, Pose
from spotgrasp.record import draw, layout
from spotgrasp.record.paths import (
    BASE_GOAL,
    CAMERAS,
    EE_PATH,
    EVENTS,
    GRASP,
    METADATA,
    OUTCOME,
    PRE_GRASP,
    SIM_TIME_TIMELINE,
    STEP_TIMELINE,
    WORLD,
    camera_path,
    estimate_path,
    measurement_path,
    metric_path,
    object_path,
    robot_link_path,
    trail_path,
    upright_path,
)

log = logging.getLogger(__name__)

# The depth sensor's pose is given in the frame of `world/cameras` (identity to the world), not
# under the colour pinhole: Rerun cannot display a pinhole nested below another pinhole.
_DEPTH_PARENT_FRAME = f"tf#/{CAMERAS}"
_VIEWER_PORT = 9876  # Rerun's default gRPC port
_EVENT_LEVELS = {"info": rr.TextLogLevel.INFO, "warn": rr.TextLogLevel.WARN}
_EVENT_LEVELS["error"] = rr.TextLogLevel.ERROR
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


class Recorder:
    """Logs a run to one `rerun.RecordingStream`; a disabled recorder does nothing."""

    def __init__(self, stream: rr.RecordingStream | None, path: Path | None = None) -> None:
        self._stream = stream
        self._path = path
        self._now = 0.0
        self._pinholes: dict[str, tuple[Intrinsics, Intrinsics]] = {}
        self._frame_times: dict[str, float] = {}
        self._estimates: dict[str, tuple[np.ndarray, np.ndarray | None]] = {}
        self._box_colours: dict[str, tuple[int, int, int]] = {}
        self._plot_lines: dict[str, list[str]] = {}  # the series of each plot so far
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

    def last_frame_time(self, camera: str) -> float | None:
        """The sim time of the last frame logged for `camera`, None before the first."""
        return self._frame_times.get(camera)

    def last_estimate(self, name: str) -> tuple[np.ndarray, np.ndarray | None] | None:
        """The last logged estimate of an object: position and covariance (None if not given)."""
        return self._estimates.get(name)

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
        self._now = sim_time
        self._stream.set_time(STEP_TIMELINE, sequence=step)
        self._stream.set_time(SIM_TIME_TIMELINE, duration=sim_time)

    # --- the run's description and its story --------------------------------------------------
    @_when_recording
    def log_metadata(self, info: Mapping[str, str | float | int | bool]) -> None:
        """Static run description: renderer, scene, seed, commit, ..."""
        self._log(METADATA, draw.table("run", info), static=True)

    @_when_recording
    def log_outcome(self, result: Mapping[str, object]) -> None:
        """The run's result as it stands now (logged again when it changes)."""
        self._log(OUTCOME, draw.table("outcome", result))

    @_when_recording
    def log_event(self, text: str, level: Literal["info", "warn", "error"] = "info") -> None:
        """A moment of the run: a phase change, a decision, a failure."""
        self._log(EVENTS, rr.TextLog(text, level=_EVENT_LEVELS[level]))

    @_when_recording
    def send_blueprint(self, blueprint: layout.Layout) -> None:
        """The viewer's layout (record/layout.py)."""
        assert self._stream is not None
        self._stream.send_blueprint(layout.blueprint(blueprint))

    # --- geometry and poses ---------------------------------------------------------------------
    @_when_recording
    def log_link_geometry(self, link: str, shapes: Sequence[draw.Shape]) -> None:
        """Static geometry of a robot link (the base is link "base")."""
        self._log_shapes(robot_link_path(link), shapes)

    @_when_recording
    def log_object_geometry(self, name: str, shapes: Sequence[draw.Shape]) -> None:
        """Static geometry of a scene object."""
        self._log_shapes(object_path(name), shapes)

    def _log_shapes(self, entity: str, shapes: Sequence[draw.Shape]) -> None:
        groups = [
            [s for s in shapes if s.kind == k] for k in ("box", "sphere", "cylinder", "capsule")
        ]
        primitives = [draw.primitives(group) for group in groups if group]
        if primitives:
            self._log(entity, *primitives, static=True)
        for i, mesh in enumerate(s for s in shapes if s.kind == "mesh"):
            self._log(
                f"{entity}/mesh_{i}",
                draw.transform(mesh.local_pose, scale=mesh.size),
                rr.Asset3D(path=mesh.mesh_path, albedo_factor=mesh.color),
                static=True,
            )

    @_when_recording
    def log_link_poses(self, poses: Mapping[str, Pose]) -> None:
        """Each link's pose in the odom (world) frame; links are siblings under world/robot."""
        for link, pose in poses.items():
            self._log(robot_link_path(link), draw.transform(pose))

    @_when_recording
    def log_object_poses(self, poses: Mapping[str, Pose]) -> None:
        """True object poses in the world frame."""
        for name, pose in poses.items():
            self._log(object_path(name), draw.transform(pose))

    @_when_recording
    def log_trail(self, what: Literal["base", "tool"], points: np.ndarray) -> None:
        """Where the base or the tool has been so far (N x 3, odom)."""
        strip = rr.LineStrips3D(
            [np.asarray(points, dtype=float)], radii=0.006, colors=[draw.TRAIL_RGB[what]]
        )
        self._log(trail_path(what), strip)

    # --- cameras ----------------------------------------------------------------------------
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
        depth_range_m: tuple[float, float] | None = None,
        upright_turns: int | None = None,
        captured_at: float | None = None,
    ) -> None:
        """One camera frame: world poses of the colour and depth optical frames and their images.

        Depth defaults to the colour intrinsics and pose (i.e. already registered to colour);
        `depth_range_m`, the sensor's range, fixes its colour scale. `upright_turns`: the
        counter-clockwise quarter turns that stand a rolled camera's image upright, logged as
        its own image. Intrinsics are logged with the first frame and again when they change
        (a camera may render at another size); logged static, they would pose a frustum at the
        origin before the first frame. `captured_at`: the sim time it was rendered, if not now
        (`last_frame_time`)."""
        self._frame_times[camera] = self._now if captured_at is None else captured_at
        depth_intrinsics = depth_intrinsics or intrinsics
        entity, depth_entity = camera_path(camera), camera_path(camera, "depth")
        if self._pinholes.get(camera) != (intrinsics, depth_intrinsics):
            self._pinholes[camera] = (intrinsics, depth_intrinsics)
            self._log(entity, draw.pinhole(intrinsics))
            self._log(
                depth_entity, draw.pinhole(depth_intrinsics, parent_frame=_DEPTH_PARENT_FRAME)
            )
        self._log(entity, draw.transform(pose))
        self._log(
            depth_entity, draw.transform(depth_pose or pose, parent_frame=_DEPTH_PARENT_FRAME)
        )
        if image is not None:
            self._log(camera_path(camera, "image"), rr.Image(image))
            if upright_turns is not None:
                upright = np.ascontiguousarray(np.rot90(image, upright_turns))
                self._log(upright_path(camera, "image"), rr.Image(upright))
        if depth_mm is not None:
            depth = rr.DepthImage(
                depth_mm,
                meter=draw.DEPTH_MM_PER_M,
                colormap=rr.components.Colormap.Turbo,
                depth_range=depth_range_m,
            )
            self._log(depth_entity, depth)

    @_when_recording
    def log_detections(
        self,
        camera: str,
        *,
        boxes_xyxy: np.ndarray,
        labels: Sequence[str],
        scores: Sequence[float] | None = None,
        upright: tuple[int, int, int] | None = None,
    ) -> None:
        """Detector output in the camera's raw pixels; an empty batch clears the last one.
        Each class has its colour; only its best box is labelled, so that overlapping boxes'
        labels do not hide each other. `upright`: (quarter turns, raw width, raw height) to
        draw the boxes on the upright image too."""
        boxes = np.asarray(boxes_xyxy, dtype=float).reshape(-1, 4)
        order = np.argsort(-np.asarray(scores)) if scores is not None else range(len(labels))
        texts = [""] * len(labels)
        for i in order:
            if labels[i] not in [labels[j] for j, t in enumerate(texts) if t]:
                texts[i] = labels[i] if scores is None else f"{labels[i]} {scores[i]:.2f}"
        for label in labels:
            self._box_colours.setdefault(
                label, draw.BOX_PALETTE[len(self._box_colours) % len(draw.BOX_PALETTE)]
            )
        colours = [self._box_colours[label] for label in labels]

        def drawn(array: np.ndarray) -> rr.Boxes2D:
            return rr.Boxes2D(
                array=array, array_format=rr.Box2DFormat.XYXY, labels=texts, colors=colours
            )

        self._log(camera_path(camera, "detections"), drawn(boxes))
        if upright is not None:
            self._log(upright_path(camera, "detections"), drawn(draw.turn_boxes(boxes, *upright)))

    # --- perception and the plan ----------------------------------------------------------------
    @_when_recording
    def log_estimate(
        self, name: str, *, position: np.ndarray, covariance: np.ndarray | None = None
    ) -> None:
        """An object's estimated position in odom, with its 2-sigma ellipsoid if given."""
        position = np.asarray(position, dtype=float)
        self._estimates[name] = (position, None if covariance is None else np.asarray(covariance))
        point = rr.Points3D([position], radii=0.025, colors=[draw.ESTIMATE_RGB])
        if covariance is None:
            self._log(estimate_path(name), point, rr.Ellipsoids3D.cleared())
            return
        variances, axes = np.linalg.eigh(np.asarray(covariance, dtype=float))
        if np.linalg.det(axes) < 0:
            axes[:, 0] = -axes[:, 0]  # a proper rotation
        half_sizes = [2.0 * np.sqrt(np.clip(variances, 0.0, None))]  # 2 sigma
        quaternions = [Rotation.from_matrix(axes).as_quat()]
        ellipsoid = rr.Ellipsoids3D(
            half_sizes=half_sizes,
            centers=[position],
            quaternions=quaternions,
            colors=[draw.ESTIMATE_RGB],
            line_radii=0.004,
        )
        self._log(estimate_path(name), point, ellipsoid)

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
        color = draw.ACCEPTED_RGB if accepted else draw.REJECTED_RGB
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
        arrow = rr.Arrows3D(
            origins=[[0.0, 0.0, 0.0]],
            vectors=[[draw.GOAL_ARROW_M, 0.0, 0.0]],
            colors=[draw.GOAL_RGB],
            radii=0.015,
            labels=["base goal"],
        )
        self._log(BASE_GOAL, draw.transform(pose), rr.TransformAxes3D(0.3), arrow)
        x, y, _ = pose.position
        yaw = pose.rotation.as_euler("xyz")[2]
        self.log_event(f"base goal: x {x:.2f} m, y {y:.2f} m, yaw {np.degrees(yaw):.0f} deg")

    @_when_recording
    def log_ee_path(self, points: np.ndarray) -> None:
        """The planned end-effector path (N×3, odom frame)."""
        path = np.asarray(points, dtype=float)
        self._log(EE_PATH, rr.LineStrips3D([path], radii=0.008, colors=[draw.PATH_RGB]))

    @_when_recording
    def log_grasp(self, pose: Pose, *, pre_grasp: Pose | None = None) -> None:
        """The chosen grasp (tool frame in odom); the arrow is the approach along tool +z, from
        the pre-grasp (its own frame, when given) to the grasp."""
        arrow = rr.Arrows3D(
            origins=[[0.0, 0.0, -draw.PRE_GRASP_M]],
            vectors=[[0.0, 0.0, draw.PRE_GRASP_M]],
            colors=[draw.GRASP_RGB],
            radii=0.008,
        )
        self._log(GRASP, draw.transform(pose), rr.TransformAxes3D(0.1), arrow)
        x, y, z = pose.position
        self.log_event(f"grasp chosen at x {x:.2f}, y {y:.2f}, z {z:.2f} m")
        if pre_grasp is not None:
            self._log(PRE_GRASP, draw.transform(pre_grasp), rr.TransformAxes3D(0.1))

    # --- plots ----------------------------------------------------------------------------------
    @_when_recording
    def log_scalar(self, plot: str, series: str, value: float) -> None:
        """One sample of a line of a plot panel (layout.PLOTS), e.g. ("base", "speed")."""
        entity = metric_path(plot, series)
        lines = self._plot_lines.setdefault(plot, [])
        if series not in lines:
            colour = draw.SERIES_PALETTE[len(lines) % len(draw.SERIES_PALETTE)]
            lines.append(series)
            style = rr.SeriesLines(names=[series.replace("_", " ")], colors=[colour], widths=[2.0])
            self._log(entity, style, static=True)
        self._log(entity, rr.Scalars(float(value)))
