"""The `localise` command's behaviour: detect, localise and fuse the target over N frames.

Description: Spot stands still in the scene; when the target's box touches the wrist image's
border, the arm turns the wrist camera to centre it (tasks/gaze.py, the grasp's gaze); each
chosen camera then renders N frames at the default camera rate; boxes of the target's class are
localised (`localise.measure`) and fused (`fusion.ObjectTrack`); the result is scored against
the true bounding-box centre.
Randomisations: the scene's (depth noise, seed).
Success conditions: none; it reports the estimate, its uncertainty, the truth and the error.
Truth is read only to score (and, for oracle boxes, to label), never by the localiser.
"""

from __future__ import annotations

import numpy as np

from spotgrasp.config import DEFAULT_CAMERA_RATE, SceneConfig
from spotgrasp.perception.fusion import FusionConfig, ObjectTrack, best_measurement
from spotgrasp.perception.localise import LocaliserConfig
from spotgrasp.perception.types import BoxSource
from spotgrasp.record import Recorder
from spotgrasp.sim.cameras import CAMERA_NAMES, CameraName
from spotgrasp.sim.world import World
from spotgrasp.tasks.gaze import centre_target
from spotgrasp.tasks.run_log import RunLogger

FRAME_PERIOD = 1.0 / DEFAULT_CAMERA_RATE


class UnknownCamera(ValueError):
    """A camera name that is none of ours."""


def cameras_for(choice: str) -> tuple[CameraName, ...]:
    """`wrist`, `spot_left`, `spot_right` or `all`."""
    if choice == "all":
        return CAMERA_NAMES
    if choice not in CAMERA_NAMES:
        raise UnknownCamera(
            f"--camera: expected one of {', '.join(CAMERA_NAMES)}, all; got '{choice}'"
        )
    return (choice,)  # type: ignore[return-value]


def run_localise(
    scene: SceneConfig,
    *,
    camera: str,
    frames: int,
    recorder: Recorder,
    boxes: BoxSource,
    localiser: LocaliserConfig | None = None,
    fusion: FusionConfig | None = None,
) -> dict:
    """Localise the scene's target from `frames` frames of each chosen camera; a JSON-able dict."""
    cameras = cameras_for(camera)
    localiser = localiser or LocaliserConfig()
    with World(scene) as world:
        detect = boxes.make(world)
        target = scene.target_object
        track = ObjectTrack(target.object_class, fusion)
        run_log = RunLogger(world, recorder)
        run_log.log_setup(cameras=cameras)
        turns = []
        if "wrist" in cameras:
            turns = centre_target(world, detect, track, localiser, masks=boxes.needs_masks)
        log = []
        for step in range(frames):
            run_log.log_step()
            for name in cameras:
                frame = world.capture(name, segmentation=boxes.needs_masks)
                detections = detect(frame)
                run_log.log_frame(frame, detections)
                measurement = best_measurement(frame, detections, track, localiser)
                if measurement is None:
                    log.append({"camera": name, "frame": step, "method": None})
                    continue
                accepted = track.update(measurement)
                log.append({**measurement.to_json(), "frame": step, "accepted": accepted})
                recorder.log_measurement(
                    target.name,
                    camera=name,
                    origin=measurement.origin,
                    position=measurement.position,
                    points=measurement.points_odom,
                    accepted=accepted,
                )
                recorder.log_estimate(
                    target.name, position=track.position, covariance=track.covariance
                )
            world.run(FRAME_PERIOD)
        truth = world.object_pose(target.name).position
        run_log.log_outcome(_outcome(track, truth, frames))
        result = {
            "camera": camera,
            "target": target.name,
            "detector": boxes.name,
            "estimated_point": "bounding-box centre",
            "frames": frames,
            "gaze_turns": turns,
            "renderer": world.sim.renderer,
            "truth_odom": [round(float(v), 4) for v in truth],
        }
    if not track.initialised:
        return {
            **result,
            "estimate_odom": None,
            "error_m": None,
            "failure": "not_detected",
            "measurements": log,
        }
    error = track.position - truth
    return {
        **result,
        **track.to_json(),
        "error_m": round(float(np.linalg.norm(error)), 4),
        "error_odom": [round(float(v), 4) for v in error],
        "failure": None,
        "measurements": log,
    }


def _outcome(track: ObjectTrack, truth: np.ndarray, frames: int) -> dict:
    """What the recording's outcome panel shows of a localisation."""
    if not track.initialised:
        return {"frames": frames, "failure": "not_detected"}
    return {
        "frames": frames,
        "estimate_odom_m": np.round(track.position, 3).tolist(),
        "truth_odom_m": np.round(truth, 3).tolist(),
        "error_m": round(float(np.linalg.norm(track.position - truth)), 4),
    }
