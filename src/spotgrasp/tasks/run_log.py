"""What a task tells the run's recording, whatever robot it drives: the `RunLog` it logs its
steps, frames, phases, failures and outcome to, and how a camera frame is logged.

In-process the run log binds the simulated world to the recorder (inprocess/run_logger.py: the
world's shapes, true poses and plots beside the robot's); a robot driven with its world in
another process (Spot over its SDK) is not recorded: `UNRECORDED`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Protocol

import numpy as np

from spotgrasp.geometry import Pose
from spotgrasp.perception.types import Detection
from spotgrasp.record import Recorder
from spotgrasp.robot import CAMERAS, CameraFrame, CameraName


class RunLog(Protocol):
    """The run's recording, one call per event."""

    def log_setup(self, *, cameras: Sequence[CameraName]) -> None:
        """Static context, once before the run: metadata, geometry, the blueprint."""
        ...

    def log_step(self) -> None:
        """The current time, and what is due at it (poses, plots, camera frames): once per
        control period, or once per still frame."""
        ...

    def log_frame(self, frame: CameraFrame, detections: Sequence[Detection] | None = None) -> None:
        """A frame perception rendered, with the boxes found in it when a detector ran."""
        ...

    def log_phase(self, name: str) -> None:
        """The strategy entered a phase."""
        ...

    def log_failure(self, reason: str, *, final: bool = True) -> None:
        """Why the run (or, not final, one attempt that will be retried) failed."""
        ...

    def log_outcome(self, result: Mapping[str, object]) -> None:
        """The run's result, as the command reports it."""
        ...


class Unrecorded:
    """The run log of a run nobody records: every event goes nowhere."""

    def log_setup(self, *, cameras: Sequence[CameraName]) -> None:
        pass

    def log_step(self) -> None:
        pass

    def log_frame(self, frame: CameraFrame, detections: Sequence[Detection] | None = None) -> None:
        pass

    def log_phase(self, name: str) -> None:
        pass

    def log_failure(self, reason: str, *, final: bool = True) -> None:
        pass

    def log_outcome(self, result: Mapping[str, object]) -> None:
        pass


UNRECORDED = Unrecorded()


def upright_turns(image_pose: Pose) -> int:
    """Counter-clockwise quarter turns (np.rot90's k) that bring the world's down nearest the
    image's down (+v). For Spot's front cameras on a body tilted less than 45 degrees this is
    their mounting roll."""
    down = image_pose.inverse().rotation.apply([0.0, 0.0, -1.0])[:2]  # (u, v) in the image
    turned = [down]
    for _ in range(3):  # each turn takes an image direction (u, v) to (v, -u)
        u, v = turned[-1]
        turned.append(np.array([v, -u]))
    return int(np.argmax([d[1] for d in turned]))


def log_frame(
    recorder: Recorder, frame: CameraFrame, detections: Sequence[Detection] | None = None
) -> None:
    """A camera frame (Spot's front ones also upright), and the boxes found in it when a
    detector ran (an empty batch clears an older frame's boxes); nothing when its exposure
    period already has a frame."""
    if not recorder.wants_frame(frame.camera, frame.time):
        return
    spec = CAMERAS[frame.camera]
    turns = upright_turns(frame.image_pose) if spec.rolled else None
    depth_turns = upright_turns(frame.depth_pose) if spec.rolled else None
    recorder.log_camera(
        frame.camera,
        intrinsics=frame.image_intrinsics,
        pose=frame.image_pose,
        image=frame.image,
        depth_mm=frame.depth_mm,
        depth_intrinsics=frame.depth_intrinsics,
        depth_pose=frame.depth_pose,
        depth_range_m=spec.depth_range,
        upright_turns=turns,
        depth_upright_turns=depth_turns,
        captured_at=frame.time,
    )
    if detections is not None:
        recorder.log_detections(
            frame.camera,
            boxes_xyxy=np.array([d.box_xyxy for d in detections]).reshape(-1, 4),
            labels=[d.label for d in detections],
            scores=[d.score for d in detections],
        )
