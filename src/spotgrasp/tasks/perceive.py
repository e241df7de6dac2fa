"""Perception as tasks use it: the shipped detectors as a box source, and the perceiver that a
grasp asks where its target is.

The perceiver sees what the robot sees: rendered frames, their intrinsics and the poses the
robot's kinematics give. The scene tells it only which class to look for.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from spotgrasp.perception.data import profile_of
from spotgrasp.perception.detector import Detector
from spotgrasp.perception.fusion import ObjectTrack, best_measurement
from spotgrasp.perception.localise import LocaliserConfig
from spotgrasp.perception.types import SEARCH_ZOOM, BoxSource, DetectFn, Detection
from spotgrasp.planning.grasps import MIN_POINTS, ObjectEstimate
from spotgrasp.record import Recorder
from spotgrasp.sim.cameras import CAMERA_NAMES, CameraFrame, CameraName
from spotgrasp.sim.world import World
from spotgrasp.tasks.run_log import log_frame

TRAINED = "trained detectors (weights/wrist.pt, weights/spot.pt)"


class TrainedDetectors:
    """The shipped detector of each camera (colour on the wrist, grayscale on Spot's front
    cameras), each loaded once, when first needed, at its own operating point."""

    def __init__(self, *, weights: Mapping[str, Path] | None = None):
        self.weights = dict(weights or {})  # profile -> weights file; default: the shipped ones
        self._loaded: dict[str, Detector] = {}

    def __call__(self, frame: CameraFrame, *, search: bool = False) -> list[Detection]:
        profile = profile_of(frame.camera)
        if profile not in self._loaded:
            self._loaded[profile] = Detector.load(self.weights.get(profile, profile))
        return self._loaded[profile].detect(frame, search=search)


def trained_boxes() -> BoxSource:
    """Boxes from the shipped detectors, shared by every world of a run."""
    detectors = TrainedDetectors()
    return BoxSource(TRAINED, lambda _world: detectors)


class DetectingPerceiver:
    """Detect the target's class in every camera, localise each box and fuse the views into one
    estimate with the object's depth points; or say why not ("not_detected", "no_depth").
    A searching perceiver asks its detector to look harder (the first look at a scene); one
    with `masks` captures segmentation masks too, for oracle boxes (perception/oracle.py)."""

    def __init__(
        self,
        detect: DetectFn,
        *,
        recorder: Recorder,
        cameras: Sequence[CameraName] = CAMERA_NAMES,
        localiser: LocaliserConfig | None = None,
        search: bool = False,
        masks: bool = False,
    ):
        self.detect = detect
        self.search = search
        self.masks = masks
        self.recorder = recorder
        self.cameras = tuple(cameras)
        self.localiser = localiser or LocaliserConfig()

    def __call__(self, world: World) -> ObjectEstimate | str:
        track = ObjectTrack(world.scene.target_object.object_class, None)
        return self.estimate(track, seen=self.observe(world, track))

    def observe(self, world: World, track: ObjectTrack) -> bool:
        """Look once with every camera and fuse what is found into `track`; whether any camera
        detected the target's class at all."""
        seen = False
        for camera in self.cameras:
            zoom = SEARCH_ZOOM if self.search else 1.0
            frame = world.capture(camera, segmentation=self.masks, zoom=zoom)
            detections = self.detect(frame, search=self.search)
            log_frame(self.recorder, frame, detections)
            seen |= any(d.label == track.label for d in detections)
            measurement = best_measurement(frame, detections, track, self.localiser)
            if measurement is not None:
                track.update(measurement)
        return seen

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
