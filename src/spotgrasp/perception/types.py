"""Values passed between detection, localisation and the layers above. No torch here."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

if TYPE_CHECKING:
    from spotgrasp.sim.cameras import CameraFrame
    from spotgrasp.sim.world import World


@dataclass(frozen=True)
class Detection:
    """One detected object in a camera frame.

    `box_xyxy` is in the pixel coordinates of the frame's raw image as the camera delivered it
    (for Spot's front cameras: the rotated raw image, not the upright view the detector ran on),
    so that it pairs with the frame's intrinsics and pose.
    """

    label: str
    score: float
    box_xyxy: np.ndarray  # x_min, y_min, x_max, y_max (float px)

    def to_json(self) -> dict:
        return {
            "label": self.label,
            "score": round(float(self.score), 4),
            "bbox_xyxy": [round(float(v), 1) for v in self.box_xyxy],
        }


# A searching detector also reads the image's tiles, each half its width and height, at its input
# size: twice the pixel scale of a plain look, so a frame to search is rendered twice as large.
SEARCH_ZOOM = 2


class DetectFn(Protocol):
    """Boxes in a camera frame. `search`: look harder, at several times the cost, for a first
    look at a scene whose object may be far and small."""

    def __call__(self, frame: CameraFrame, *, search: bool = False) -> list[Detection]: ...


@dataclass(frozen=True)
class BoxSource:
    """Where a run's boxes come from: a name for its results, a detector for a given world, and
    whether that detector reads the frames' segmentation masks (only the oracle does)."""

    name: str
    make: Callable[[World], DetectFn]
    needs_masks: bool = False
