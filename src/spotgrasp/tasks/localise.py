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

from collections.abc import Sequence

import numpy as np

from spotgrasp.config import DEFAULT_CAMERA_RATE, SceneConfig
from spotgrasp.perception.localisation.fusion import FusionConfig, ObjectTrack, best_measurement
from spotgrasp.perception.localisation.localise import LocaliserConfig
from spotgrasp.perception.types import DetectFn
from spotgrasp.record import Recorder
from spotgrasp.robot import CAMERA_NAMES, CameraName, Robot
from spotgrasp.tasks.execution import let_pass
from spotgrasp.tasks.gaze import centre_target
from spotgrasp.tasks.outcome import Judge
from spotgrasp.tasks.run_log import RunLog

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


def localise_target(
    robot: Robot,
    *,
    scene: SceneConfig,
    judge: Judge,
    run_log: RunLog,
    recorder: Recorder,
    detect: DetectFn,
    cameras: Sequence[CameraName],
    frames: int,
    masks: bool = False,
    localiser: LocaliserConfig | None = None,
    fusion: FusionConfig | None = None,
) -> dict:
    """Localise the scene's target from `frames` frames of each of `cameras` (`masks`: capture
    segmentation, for oracle boxes); a JSON-able dict, scored against the judge's truth."""
    localiser = localiser or LocaliserConfig()
    target = scene.target_object
    track = ObjectTrack(target.object_class, fusion)
    run_log.log_setup(cameras=cameras)
    turns = []
    if "wrist" in cameras:
        turns = centre_target(robot, detect, track, localiser, masks=masks)
    log = []
    for step in range(frames):
        run_log.log_step()
        for name in cameras:
            frame = robot.capture(name, segmentation=masks)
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
            recorder.log_estimate(target.name, position=track.position, covariance=track.covariance)
        let_pass(robot, FRAME_PERIOD)
    truth = judge.object_pose(target.name).position
    run_log.log_outcome(_outcome(track, truth, frames))
    result = {
        "target": target.name,
        "estimated_point": "bounding-box centre",
        "frames": frames,
        "gaze_turns": turns,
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
