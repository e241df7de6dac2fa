"""Values passed between detection, localisation and the layers above. No torch here."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
