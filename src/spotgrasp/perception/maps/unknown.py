"""Things no detector named: depth points standing off the floor that no detection box holds,
mapped on a floor grid so that Spot and the arm keep clear of them too (issue 24: a blue box on
the wide family's blue floor went undetected, and Spot walked into it).

Each frame of a mapping camera gives a verdict on the grid cells its depth sees well: a cell
whose points stand off the floor (above the floor by more than their depth noise, as the
localiser's foreground test) in at least OCCUPIED_SHARE of them, and in MIN_STANDING or more, is
seen occupied; one where almost none do is seen free. A cell counts from the first frame that
sees it occupied (the stop-and-go strategies look once before they walk) until one sees it free
(a pushed object's old place). With every object named, 48 wrist frames of development scenes
(standard seed 0, scenes 40-45, realistic depth) saw no cell occupied.

Left out: points inside any detection box (a named object is mapped as itself), points near the
target's estimate, points on or beside Spot's footprint, points nearer than MIN_RANGE_M to the
camera (the gripper's own fingers) or farther than MAX_RANGE_M (the noise there, 5 cm and more,
reaches the height of a small object). Ground truth never enters.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from spotgrasp.geometry import SE2
from spotgrasp.perception.localisation.depth_points import Registered, in_box, standing_off_floor
from spotgrasp.perception.localisation.localise_config import FLOOR_Z, LocaliserConfig
from spotgrasp.perception.types import Detection
from spotgrasp.sim.avoidance import BODY_HALF_LENGTH, BODY_HALF_WIDTH
from spotgrasp.sim.cameras import CameraFrame

Cell = tuple[int, int]

CELL_M = 0.1  # m: the grid's pitch
MIN_RANGE_M = 0.4  # m from the depth sensor
MAX_RANGE_M = 2.5  # m from the depth sensor: 4.7 cm of noise there (the localiser's model)
MAX_HEIGHT_M = 1.0  # m: above this a point is not an object on the floor
MIN_CELL_POINTS = 20  # points a cell needs in a frame for any verdict
OCCUPIED_SHARE = 0.3  # of a cell's points standing off the floor: occupied
MIN_STANDING = 20  # standing points an occupied cell needs in the frame
FREE_SHARE = 0.05  # at most this share: free (noise lifts a few floor points over the line)
BOX_MARGIN = 0.15  # of a detection box's size, added on each side (depth bleeds at its edges)
TARGET_CLEARANCE_M = 0.3  # m round the target's estimate: its own points (it is ~0.25 m across)
BODY_CLEARANCE_M = 0.15  # m beyond Spot's footprint: its legs, seen from the arm
HEIGHT_PERCENTILE = 97.5  # of a cell's standing points: its height, robust to speckle


@dataclass(frozen=True)
class CellView:
    """One frame's verdict: the cells it saw occupied (with their height) and those it saw free."""

    occupied: dict[Cell, float]
    free: frozenset[Cell]


def view_cells(
    frame: CameraFrame,
    registered: Registered,
    detections: Sequence[Detection],
    *,
    target: np.ndarray | None,
    body: SE2,
    config: LocaliserConfig,
) -> CellView:
    """The frame's verdict on the cells its depth sees (see the module's docstring)."""
    points, pixels, depth = registered
    ranges, _, standing = standing_off_floor(points, depth, frame.depth_pose.position, config)
    keep = (ranges > MIN_RANGE_M) & (ranges < MAX_RANGE_M) & (points[:, 2] < MAX_HEIGHT_M)
    for detection in detections:
        keep &= ~in_box(pixels, detection.box_xyxy, BOX_MARGIN)
    if target is not None:
        keep &= np.hypot(*(points[:, :2] - target[:2]).T) > TARGET_CLEARANCE_M
    keep &= _off_body(points, body)
    points, standing = points[keep], standing[keep]
    cells = np.floor(points[:, :2] / CELL_M).astype(np.int64)
    keys, index, counts = np.unique(
        (cells[:, 0] + _OFFSET) * _SPAN + cells[:, 1] + _OFFSET,
        return_inverse=True,
        return_counts=True,
    )
    standing_counts = np.bincount(index, weights=standing, minlength=len(keys))
    enough = counts >= MIN_CELL_POINTS
    occupied: dict[Cell, float] = {}
    occupied_cells = (standing_counts >= OCCUPIED_SHARE * counts) & (
        standing_counts >= MIN_STANDING
    )
    for k in np.flatnonzero(enough & occupied_cells):
        heights = points[(index == k) & standing, 2]
        occupied[_cell(keys[k])] = float(np.percentile(heights, HEIGHT_PERCENTILE)) - FLOOR_Z
    free = (_cell(key) for key in keys[enough & (standing_counts <= FREE_SHARE * counts)])
    return CellView(occupied, frozenset(free))


# a cell as one int64 for np.unique: (i + OFFSET) * SPAN + (j + OFFSET), cells within 100 km
_OFFSET, _SPAN = 1 << 20, 1 << 21


def _cell(key: np.int64) -> Cell:
    i, j = divmod(int(key), _SPAN)
    return (i - _OFFSET, j - _OFFSET)


class UnknownCells:
    """The grid of cells seen occupied by things no detector named, over a run's frames."""

    def __init__(self) -> None:
        self._height: dict[Cell, float] = {}  # the cells that count, and how high each stands

    def update(self, view: CellView) -> bool:
        """Fuse one frame's verdict; whether the set of cells that count changed."""
        before = set(self._height)
        for cell in view.free:
            self._height.pop(cell, None)
        for cell, height in view.occupied.items():
            self._height[cell] = max(self._height.get(cell, 0.0), height)
        return set(self._height) != before

    def boxes(self, *, target: np.ndarray | None = None) -> list[tuple[np.ndarray, np.ndarray]]:
        """Each cluster of touching cells as an upright box: its centre and half extents; with
        the `target`'s estimate, less the cells round it (seen before it was found: itself)."""
        cells = set(self._height)
        if target is not None:
            cells = {c for c in cells if _cell_distance(c, target) > TARGET_CLEARANCE_M}
        boxes = []
        for cluster in _clusters(cells):
            cells = np.array(sorted(cluster))
            low = cells.min(axis=0) * CELL_M
            high = (cells.max(axis=0) + 1) * CELL_M
            height = max(self._height[c] for c in cluster)
            centre = np.array([*(low + high) / 2.0, FLOOR_Z + height / 2.0])
            boxes.append((centre, np.array([*(high - low) / 2.0, height / 2.0])))
        return boxes


def _cell_distance(cell: Cell, point: np.ndarray) -> float:
    """From a cell's centre to a point, on the floor."""
    centre = (np.asarray(cell) + 0.5) * CELL_M
    return float(np.hypot(*(centre - point[:2])))


def _off_body(points: np.ndarray, body: SE2) -> np.ndarray:
    """Points farther than BODY_CLEARANCE_M from Spot's footprint capsule (its axis segment
    grown by BODY_HALF_WIDTH, sim/avoidance.py)."""
    heading = np.array([np.cos(body.yaw), np.sin(body.yaw)])
    relative = points[:, :2] - [body.x, body.y]
    half = BODY_HALF_LENGTH - BODY_HALF_WIDTH
    along = np.clip(relative @ heading, -half, half)
    gap = np.linalg.norm(relative - along[:, None] * heading, axis=1)
    return gap > BODY_HALF_WIDTH + BODY_CLEARANCE_M


def _clusters(cells: set[Cell]) -> list[set[Cell]]:
    """Connected groups of cells (8-neighbours)."""
    left, groups = set(cells), []
    while left:
        stack, group = [left.pop()], set()
        while stack:
            i, j = stack.pop()
            group.add((i, j))
            for di in (-1, 0, 1):
                for dj in (-1, 0, 1):
                    neighbour = (i + di, j + dj)
                    if neighbour in left:
                        left.remove(neighbour)
                        stack.append(neighbour)
        groups.append(group)
    return groups
