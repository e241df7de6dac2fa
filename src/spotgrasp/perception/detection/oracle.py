"""Oracle boxes: a "detector" read off the ground-truth segmentation masks.

It isolates localisation from detection in benchmarks and tests, and every result that uses it
says "oracle boxes". Nothing that decides what the robot does (plan, grasp) is given it.
"""

from __future__ import annotations

import numpy as np

from spotgrasp.perception.types import BoxSource, DetectFn, Detection
from spotgrasp.sim.cameras import CameraFrame
from spotgrasp.sim.world import World

MIN_ORACLE_PIXELS = 20  # a mask smaller than this is not a detectable object


def box_from_mask(mask: np.ndarray, body: int) -> np.ndarray | None:
    """The tight box (x_min, y_min, x_max, y_max) around a body's pixels in a segmentation mask."""
    rows, cols = np.nonzero(mask == body)
    if len(rows) < MIN_ORACLE_PIXELS:
        return None
    return np.array([cols.min(), rows.min(), cols.max() + 1, rows.max() + 1], dtype=float)


def oracle_detector(world: World) -> DetectFn:
    """Perfect boxes from the frame's image segmentation (capture with segmentation=True); a
    search can find nothing more."""
    classes = {world.objects[obj.name]: obj.object_class for obj in world.scene.objects}

    def detect(frame: CameraFrame, *, search: bool = False) -> list[Detection]:
        if frame.image_segmentation is None:
            raise ValueError("oracle boxes need frames captured with segmentation=True")
        found = []
        for body, label in classes.items():
            box = box_from_mask(frame.image_segmentation, body)
            if box is not None:
                found.append(Detection(label, 1.0, box))
        return found

    return detect


ORACLE_BOXES = BoxSource("oracle boxes", oracle_detector, needs_masks=True)
