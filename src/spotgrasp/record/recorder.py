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

from spotgrasp.files import partial_path_for
from spotgrasp.geometry import Intrinsics, Pose
from spotgrasp.record import draw, frames, layout
from spotgrasp.record.paths import (
    BASE_GOAL,
    EE_PATH,
    EVENTS,
    GRASP,
    LEGEND,
    METADATA,
    OUTCOME,
    PRE_GRASP,
    SIM_TIME_TIMELINE,
    STEP_TIMELINE,
    WORLD,
    estimate_path,
    measurement_path,
    metric_path,
    object_path,
    robot_link_path,
    trail_path,
)

log = logging.getLogger(__name__)

_VIEWER_PORT = 9876  # Rerun's default gRPC port
_FILE_BATCHING = {"flush_tick": 60.0, "flush_num_bytes": 32 * 2**20}  # s of wall time, bytes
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
        self._now = (0, 0.0)  # (step, sim_time) of what is logged now
        self._clock: Callable[[], tuple[int, float]] | None = None
        self._cameras = frames.CameraLog(self._log)
        self._estimates: dict[str, tuple[np.ndarray, np.ndarray | None, float]] = {}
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
        # A file alone takes few, large chunks (they load fast); a viewer beside it, the SDK's
        # live batching.
        batching = None if spawn else rr.ChunkBatcherConfig(**_FILE_BATCHING)
        stream = rr.RecordingStream(application_id, batcher_config=batching)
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

    def last_estimate(self, name: str) -> tuple[np.ndarray, np.ndarray | None] | None:
        """The last logged estimate of an object: position and covariance (None if not given)."""
        estimate = self._estimates.get(name)
        return None if estimate is None else estimate[:2]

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
        self._time()
        self._stream.log(entity, *archetypes, static=static)

    def _time(self) -> float:
        """The sim time things are logged at now: the followed clock's, if any."""
        if self._clock is not None and (now := self._clock()) != self._now:
            self.set_time(step=now[0], sim_time=now[1])
        return self._now[1]

    @_when_recording
    def set_time(self, *, step: int, sim_time: float) -> None:
        """Set the current time on both timelines (sim_time in seconds)."""
        assert self._stream is not None
        self._now = (step, sim_time)
        self._stream.set_time(STEP_TIMELINE, sequence=step)
        self._stream.set_time(SIM_TIME_TIMELINE, duration=sim_time)

    @_when_recording
    def follow_clock(self, clock: Callable[[], tuple[int, float]]) -> None:
        """Log everything from now on at `clock()`'s (step, sim_time) at that moment: a world's
        clock stamps each frame, estimate and event with when it happened, whoever logs it."""
        self._clock = clock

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
        """The viewer's layout (record/layout.py), and the legend of its 3D views."""
        assert self._stream is not None
        self._stream.send_blueprint(layout.blueprint(blueprint))
        self._log(
            LEGEND, rr.TextDocument(layout.LEGEND_3D, media_type="text/markdown"), static=True
        )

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

    # --- cameras (record/frames.py) -------------------------------------------------------
    @_when_recording
    def set_camera_streams(self, streams: Mapping[str, frames.CameraStream]) -> None:
        """Each camera's rate and image size: its stream keeps one frame per exposure period,
        all of that size."""
        self._cameras.set_streams(streams)

    def wants_frame(self, camera: str, at: float) -> bool:
        """Whether a frame of `camera` rendered at `at` (s) would be logged: the first of its
        exposure period, and the recorder records."""
        return self.enabled and self._cameras.wants_frame(camera, at)

    def camera_stream(self, camera: str) -> frames.CameraStream | None:
        return self._cameras.stream(camera)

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
        depth_upright_turns: int | None = None,
        captured_at: float | None = None,
    ) -> None:
        """One camera frame: world poses of the colour and depth optical frames and their images.

        Depth defaults to the colour intrinsics and pose (i.e. already registered to colour);
        `depth_range_m`, the sensor's range, fixes its colour scale. `upright_turns`,
        `depth_upright_turns`: the counter-clockwise quarter turns that stand a rolled camera's
        image and depth upright, logged as their own images. An image of another size than its
        stream's is resized to it. Intrinsics are logged with the first frame and again when
        they change; logged static, they would pose a frustum at the origin before the first
        frame. `captured_at`: the sim time it was rendered (its exposure period), if not now."""
        self._cameras.log_camera(
            camera,
            time=self._time() if captured_at is None else captured_at,
            intrinsics=intrinsics,
            pose=pose,
            image=image,
            depth_mm=depth_mm,
            depth_intrinsics=depth_intrinsics,
            depth_pose=depth_pose,
            depth_range_m=depth_range_m,
            upright_turns=upright_turns,
            depth_upright_turns=depth_upright_turns,
        )

    @_when_recording
    def log_detections(
        self,
        camera: str,
        *,
        boxes_xyxy: np.ndarray,
        labels: Sequence[str],
        scores: Sequence[float] | None = None,
    ) -> None:
        """Detector output in the pixels of the camera's last frame; an empty batch clears the
        last one. One box per object (draw.distinct_boxes), each labelled, each class in its
        colour; drawn on the upright image too where the frame had one."""
        self._cameras.log_detections(camera, boxes_xyxy, labels, scores)

    # --- perception and the plan ----------------------------------------------------------------
    @_when_recording
    def log_estimate(
        self, name: str, *, position: np.ndarray, covariance: np.ndarray | None = None
    ) -> None:
        """An object's estimated position in odom, with its 2-sigma ellipsoid if given."""
        position = np.asarray(position, dtype=float)
        cov = None if covariance is None else np.asarray(covariance, dtype=float)
        self._estimates[name] = (position, cov, self._time())
        self._log(estimate_path(name), *draw.estimate(position, cov, age=0.0))

    @_when_recording
    def refresh_estimates(self) -> None:
        """Every estimate again at the current time, labelled with its age: the viewer shows
        how old the belief is that the strategy acts on (a grasp no longer looks)."""
        now = self._time()
        for name, (position, covariance, since) in self._estimates.items():
            if since != now:  # not just logged
                self._log(estimate_path(name), *draw.estimate(position, covariance, now - since))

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
        self._log(BASE_GOAL, draw.transform(pose), rr.TransformAxes3D(0.3), draw.goal_arrow())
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
        self._log(GRASP, draw.transform(pose), rr.TransformAxes3D(0.1), draw.approach_arrow())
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
