"""Which camera frames a recording keeps, at what size, and how their pixels are stored.

A camera exposes at its rate, so its stream holds one frame per exposure period: the first one
rendered in it, perception's or the recorder's own. Every image of a stream has one size (a
searching look's zoomed frame is shrunk to it). Colour and grey images are stored as JPEG; depth
as 16-bit PNG in millimetres, rounded to DEPTH_STEP_MM: the viewer's colour map has 256 steps
over a 3.7-3.8 m range (1.5 cm each), and exact millimetres of noisy depth compress 1.5-2 times
worse (a wrist frame at 2 m: 127 KB in mm, 87 KB in cm; raw, 259 KB). Measured on `make demo`
(42 frames a camera): JPEG 6.5 KB a wrist frame, 10-12 KB a Spot one; PNG depth 21-39 KB; all
pixels 7.9 MB where raw ones were 114 MB.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import cv2
import numpy as np
import rerun as rr

from spotgrasp.geometry import Intrinsics, Pose
from spotgrasp.record import draw
from spotgrasp.record.paths import CAMERAS, camera_path, upright_path

MM_PER_M = 1000.0  # depth images are 16-bit millimetres (FACTS.md §1, §2)
JPEG_QUALITY = 80
DEPTH_STEP_MM = 10
PERIOD_SLACK = 1e-6  # a frame rendered on a period's boundary opens the new period
# The depth sensor's pose is given in the frame of `world/cameras` (identity to the world), not
# under the colour pinhole: Rerun cannot display a pinhole nested below another pinhole.
_DEPTH_PARENT_FRAME = f"tf#/{CAMERAS}"


@dataclass(frozen=True)
class CameraStream:
    """How often a camera exposes, and the (width, height) of its images in the recording."""

    rate_hz: float
    size: tuple[int, int]

    def period(self, time: float) -> int:
        """The exposure period that `time` (s) falls in."""
        return math.floor(time * self.rate_hz + PERIOD_SLACK)

    def closes(self, time: float, timestep: float) -> bool:
        """Whether a step at `time` is the last of its exposure period."""
        return self.period(time + timestep) > self.period(time)


def fitted(image: np.ndarray, size: tuple[int, int] | None) -> tuple[np.ndarray, float]:
    """The image at `size` (unchanged if None or already so) and the scale that took it there."""
    height, width = image.shape[:2]
    if size is None or (width, height) == size:
        return image, 1.0
    return cv2.resize(image, size, interpolation=cv2.INTER_AREA), size[0] / width


def encoded_image(image: np.ndarray, turns: int = 0) -> rr.EncodedImage:
    """A colour or grey image as JPEG, turned `turns` counter-clockwise quarter turns first."""
    turned = np.ascontiguousarray(np.rot90(image, turns))
    return rr.Image(turned).compress(jpeg_quality=JPEG_QUALITY)


def encoded_depth(
    depth_mm: np.ndarray, range_m: tuple[float, float] | None, turns: int = 0
) -> rr.EncodedDepthImage:
    """16-bit millimetres as PNG, its colour range in the same millimetres (`meter` says how
    many make a metre: the range must be in the image's unit, or every pixel saturates)."""
    step = DEPTH_STEP_MM
    coarse = (np.round(np.rot90(depth_mm, turns) / step) * step).astype(np.uint16)
    ok, png = cv2.imencode(".png", np.ascontiguousarray(coarse))
    if not ok:
        raise ValueError("depth image could not be PNG-encoded")
    depth_range = None if range_m is None else [v * MM_PER_M for v in range_m]
    return rr.EncodedDepthImage(
        png.tobytes(),
        media_type="image/png",
        meter=MM_PER_M,
        colormap=rr.components.Colormap.Turbo,
        depth_range=depth_range,
    )


class CameraLog:
    """The cameras of one recording: each stream's rate and size, and what each has logged."""

    def __init__(self, log: Callable[..., None]) -> None:
        self._log = log
        self._streams: dict[str, CameraStream] = {}
        self._periods: dict[str, int] = {}  # the exposure period of each camera's last frame
        self._pinholes: dict[str, tuple[Intrinsics, Intrinsics]] = {}
        # each camera's last image: the scale it was logged at, its upright turns and size
        self._images: dict[str, tuple[float, int | None, tuple[int, int]]] = {}
        self._box_colours: dict[str, tuple[int, int, int]] = {}

    def set_streams(self, streams: Mapping[str, CameraStream]) -> None:
        self._streams = dict(streams)

    def stream(self, camera: str) -> CameraStream | None:
        return self._streams.get(camera)

    def wants_frame(self, camera: str, at: float) -> bool:
        """Whether a frame rendered at `at` is the first of its exposure period (a camera
        without a stream takes every frame)."""
        stream = self._streams.get(camera)
        return stream is None or self._periods.get(camera) != stream.period(at)

    def log_camera(
        self,
        camera: str,
        *,
        time: float,
        intrinsics: Intrinsics,
        pose: Pose,
        image: np.ndarray | None,
        depth_mm: np.ndarray | None,
        depth_intrinsics: Intrinsics | None,
        depth_pose: Pose | None,
        depth_range_m: tuple[float, float] | None,
        upright_turns: int | None,
        depth_upright_turns: int | None,
    ) -> None:
        """See Recorder.log_camera."""
        stream = self._streams.get(camera)
        if stream is not None:
            self._periods[camera] = stream.period(time)
        scale = 1.0
        if image is not None:
            image, scale = fitted(image, None if stream is None else stream.size)
            height, width = image.shape[:2]
            self._images[camera] = (scale, upright_turns, (width, height))
        if scale != 1.0:
            intrinsics = intrinsics.scaled(scale)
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
            self._log(camera_path(camera, "image"), encoded_image(image))
            if upright_turns is not None:
                self._log(upright_path(camera, "image"), encoded_image(image, upright_turns))
        if depth_mm is not None:
            self._log(depth_entity, encoded_depth(depth_mm, depth_range_m))
            if depth_upright_turns is not None:
                upright = encoded_depth(depth_mm, depth_range_m, depth_upright_turns)
                self._log(upright_path(camera, "depth"), upright)

    def log_detections(
        self,
        camera: str,
        boxes_xyxy: np.ndarray,
        labels: Sequence[str],
        scores: Sequence[float] | None,
    ) -> None:
        """See Recorder.log_detections."""
        boxes = np.asarray(boxes_xyxy, dtype=float).reshape(-1, 4)
        scores = [1.0] * len(labels) if scores is None else list(scores)
        kept = draw.distinct_boxes(boxes, scores)
        for label in labels:
            self._box_colours.setdefault(
                label, draw.BOX_PALETTE[len(self._box_colours) % len(draw.BOX_PALETTE)]
            )
        scale, turns, size = self._images.get(camera, (1.0, None, (0, 0)))
        boxes = boxes[kept] * scale
        texts = [f"{labels[i]} {scores[i]:.2f}" for i in kept]
        colours = [self._box_colours[labels[i]] for i in kept]

        def drawn(array: np.ndarray) -> rr.Boxes2D:
            return rr.Boxes2D(
                array=array, array_format=rr.Box2DFormat.XYXY, labels=texts, colors=colours
            )

        self._log(camera_path(camera, "detections"), drawn(boxes))
        if turns is not None:
            turned = draw.turn_boxes(boxes, turns, *size)
            self._log(upright_path(camera, "detections"), drawn(turned))
