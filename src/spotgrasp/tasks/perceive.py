"""Perception as tasks use it: the shipped detectors as a box source, and the perceiver that a
grasp asks where its target is.

The perceiver sees what the robot sees: rendered frames, their intrinsics and the poses the
robot's kinematics give. The scene tells it only which class to look for. A look's frames are
exposed at one instant and its result is usable only after the compute profile's latency
(tasks/compute.py): a perceiver charged on an executor waits for it, physics running on; the
closed loop exposes now and fuses when the result is due.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from spotgrasp.perception.datasets.data import profile_of
from spotgrasp.perception.detection.detector import SEARCH_GRID, Detector
from spotgrasp.perception.localisation.depth_points import registered_depth
from spotgrasp.perception.localisation.fusion import ObjectTrack, best_measurement
from spotgrasp.perception.localisation.localise import LocaliserConfig, Measurement
from spotgrasp.perception.maps.obstacles import MAPPING_CAMERAS, ObstacleMap, measure_others
from spotgrasp.perception.maps.unknown import CellView, view_cells
from spotgrasp.perception.types import SEARCH_ZOOM, BoxSource, DetectFn, Detection
from spotgrasp.planning.grasps import MIN_POINTS, ObjectEstimate
from spotgrasp.record import Recorder
from spotgrasp.robot import CAMERA_NAMES, CameraFrame, CameraName, FrameLost, Robot
from spotgrasp.tasks.run_log import log_frame

if TYPE_CHECKING:
    from spotgrasp.tasks.execution import Executor

TRAINED = "trained detectors (weights/wrist.pt, weights/spot.pt)"
SEARCH_PASSES = 1 + SEARCH_GRID**2  # detector passes a searching look makes per frame


class TrainedDetectors:
    """The shipped detector of each camera (colour on the wrist, grayscale on Spot's front
    cameras), each loaded once, when first needed, at its own operating point."""

    def __init__(self, *, weights: Mapping[str, Path] | None = None):
        self.weights = dict(weights or {})  # profile -> weights file; default: the shipped ones
        self._loaded: dict[str, Detector] = {}

    def __call__(self, frame: CameraFrame, *, search: bool = False) -> list[Detection]:
        return self._detector(profile_of(frame.camera)).detect(frame, search=search)

    def load(self) -> None:
        """Load every detector of `weights` now (while their files exist)."""
        for profile in self.weights:
            self._detector(profile)

    def _detector(self, profile: str) -> Detector:
        if profile not in self._loaded:
            self._loaded[profile] = Detector.load(self.weights.get(profile, profile))
        return self._loaded[profile]


def trained_boxes() -> BoxSource:
    """Boxes from the shipped detectors, shared by every world of a run."""
    detectors = TrainedDetectors()
    return BoxSource(TRAINED, lambda _world: detectors)


@dataclass(frozen=True)
class Look:
    """Frames exposed together, what was measured in them, and when that is usable."""

    exposed_at: float  # s, simulated
    ready_at: float
    seen: bool  # a camera detected the target's class
    measurements: tuple[Measurement, ...]  # one per camera that localised it, in odom
    others: tuple[Measurement, ...] = ()  # the objects of other classes localised, in odom
    obstacle_map: ObstacleMap | None = None  # where `others` and `cells` are fused
    cells: CellView | None = None  # a mapping camera's verdict on the cells of unnamed things


class DetectingPerceiver:
    """Detect the target's class in every camera, localise each box and fuse the views into one
    estimate with the object's depth points; or say why not ("not_detected", "no_depth").
    Objects of other classes are localised too and fused into `obstacles` (one map for a run,
    which its planner reads: perception/maps/obstacles.py).
    A searching perceiver asks its detector to look harder (the first look at a scene); one
    with `masks` captures segmentation masks too, for oracle boxes (perception/detection/oracle.py).
    Charged on an `executor`, a look takes its latency; otherwise it is free (the commands that
    perceive without running a grasp)."""

    def __init__(
        self,
        detect: DetectFn,
        *,
        recorder: Recorder,
        cameras: Sequence[CameraName] = CAMERA_NAMES,
        localiser: LocaliserConfig | None = None,
        search: bool = False,
        masks: bool = False,
        executor: Executor | None = None,
        obstacles: ObstacleMap | None = None,
    ):
        self.detect = detect
        self.executor = executor
        self.search = search
        self.masks = masks
        self.recorder = recorder
        self.cameras = tuple(cameras)
        self.localiser = localiser or LocaliserConfig()
        self.obstacles = obstacles

    def __call__(self, robot: Robot, target_class: str) -> ObjectEstimate | str:
        track = ObjectTrack(target_class, None)
        return self.estimate(track, seen=self.observe(robot, track))

    def charged_on(
        self, executor: Executor, *, obstacles: ObstacleMap | None = None
    ) -> DetectingPerceiver:
        """The same perceiver, its looks taking their latency on `executor`'s clock (and its
        other objects fused into `obstacles`, if given)."""
        return DetectingPerceiver(
            self.detect,
            recorder=self.recorder,
            cameras=self.cameras,
            localiser=self.localiser,
            search=self.search,
            masks=self.masks,
            executor=executor,
            obstacles=obstacles or self.obstacles,
        )

    def observe(self, robot: Robot, track: ObjectTrack) -> bool:
        """Look once with every camera and, once the result is due, fuse what was found into
        `track`; whether any camera detected the target's class at all."""
        look = self.expose(robot, track)
        if self.executor is not None:
            self.executor.think(look.ready_at - robot.time)
        return self.fuse(look, track)

    def expose(self, robot: Robot, track: ObjectTrack) -> Look:
        """Expose every camera now and measure the target in each frame that arrives (boxes are
        matched to `track` as it is now); the result is due after the look's latency."""
        seen, measurements, others, spent = False, [], [], 0.0
        cells, maps, delivered = None, 0, 0
        for camera in self.cameras:
            zoom = SEARCH_ZOOM if self.search else 1.0
            # the render is the camera's work, not the robot's computer's: not charged
            try:
                frame = robot.capture(camera, segmentation=self.masks, zoom=zoom)
            except FrameLost:
                continue  # nothing arrived: nothing to detect, nothing charged
            delivered += 1
            started = time.perf_counter()
            detections = self.detect(frame, search=self.search)
            mapping = self.obstacles is not None and camera in MAPPING_CAMERAS
            # one registration of the frame's depth serves every box localised in it
            registered = registered_depth(frame) if mapping else None
            measurement = best_measurement(
                frame, detections, track, self.localiser, registered=registered
            )
            if mapping:
                others += measure_others(
                    frame, detections, track.label, self.localiser, registered=registered
                )
                target = track.position if track.initialised else None
                cells = view_cells(
                    frame,
                    registered,
                    detections,
                    target=target,
                    body=robot.base_pose(),
                    config=self.localiser,
                )
                maps += 1
            spent += time.perf_counter() - started
            log_frame(self.recorder, frame, detections)
            seen |= any(d.label == track.label for d in detections)
            if measurement is not None:
                measurements.append(measurement)
        latency = 0.0
        if self.executor is not None:
            frames = delivered
            passes = frames * (SEARCH_PASSES if self.search else 1)
            latency = self.executor.compute.look(
                wall=spent, frames=frames, passes=passes, boxes=len(others), maps=maps
            )
        ready = robot.time + latency
        return Look(
            robot.time, ready, seen, tuple(measurements), tuple(others), self.obstacles, cells
        )

    @staticmethod
    def fuse(look: Look, track: ObjectTrack) -> bool:
        """Fuse a look's measurements into `track` (each dated by its frame's exposure);
        whether the look saw the target's class. The other objects go to the look's map."""
        for measurement in look.measurements:
            track.update(measurement)
        if look.obstacle_map is not None:
            look.obstacle_map.update(look.others, look.cells)
        return look.seen

    @staticmethod
    def estimate(track: ObjectTrack, *, seen: bool) -> ObjectEstimate | str:
        """The track as a grasp needs it, or why not. The shape comes from each camera's latest
        view only: a moving robot's older, farther views are noisier (depth error grows with
        range squared) and would blur it."""
        if not track.initialised:
            return "no_depth" if seen else "not_detected"
        views = tuple(p for p in track.latest_points.values() if len(p))
        if sum(len(v) for v in views) < MIN_POINTS:
            return "no_depth"  # placed by the floor ray alone: no shape to grasp by
        return ObjectEstimate(track.position, track.covariance, views)
