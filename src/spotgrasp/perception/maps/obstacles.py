"""Everything perception sees besides the target: one track per object of another class, with
its extent, for the planning scene and for Spot's walk (DESIGN §6: the world is not only the
target).

Each detection of a class other than the target's is localised as the target is
(`localise.measure`) and fused into the nearest track of its class within `ASSOCIATION_M`, or
starts a new one. An obstacle's extent is an upright square box about its fused centre: its
half-width is how far its latest depth points reach from the centre (a camera sees one side, so
the far side is taken to reach as far), at least half its height, grown by two standard
deviations of the centre's horizontal error, so a far, floor-ray-placed object is a wide one and
shrinks as Spot nears it. Ground truth never enters.

Things no detector named (depth points standing off the floor outside every box) are mapped
on a floor grid (perception/maps/unknown.py), each cluster of cells an obstacle `unknown#k`.

Only the wrist camera's views are mapped (`MAPPING_CAMERAS`): on the way to a bear the front
cameras' grayscale detector, at its recall-first operating point (precision 0.77 on its val
split, weights/spot.json), reads boxes and mugs at scores up to 0.96 round the bear as the arm
reaches into their view (configs/box_on_the_way.yaml: nine objects where there is one), and
each false object there bars a grasp. The wrist camera sees the way ahead from the look pose
(1.5-5 m) and the bear's surroundings while it gazes at it.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from spotgrasp.perception.localisation.depth_points import Registered
from spotgrasp.perception.localisation.fusion import FusionConfig, ObjectTrack
from spotgrasp.perception.localisation.localise import (
    BARE_FLOOR,
    LocaliserConfig,
    Measurement,
    measure,
)
from spotgrasp.perception.localisation.localise_config import FLOOR_Z
from spotgrasp.perception.maps.unknown import CellView, UnknownCells
from spotgrasp.perception.types import Detection
from spotgrasp.sim.avoidance import Keepout
from spotgrasp.sim.cameras import CameraFrame

log = logging.getLogger(__name__)

# m: a measurement this near a track of its class is that object. Scenes keep objects >= 0.35 m
# apart (configs/scene.yaml), and a centre seen from afar is off by up to ~0.15 m (Table 5.3).
ASSOCIATION_M = 0.3
# m: an obstacle centred this near the target is the target seen under another label (a
# misdetection), not a second object: the bear's own footprint is about 0.2 m across.
SAME_AS_TARGET_M = 0.15
# m: a box of another class whose depth points all stand this high above the floor (their 5th
# percentile) is not an object resting on it: the tallest catalogue object besides the bear, a
# box at twice its size, is 0.18 m, and its lowest points are at 0.07-0.11 m (the foreground
# test drops those nearer the floor). The wrist detector reads the gripper's own fingers, over
# the bear at the pre-grasp, as a duck (standard development seed 0, scene 2: two "ducks" with
# points 0.56-0.59 m up, 0.32 m from the bear, barred every grasp of the sequential strategy).
FLOATING_M = 0.3
FLOATING_PERCENTILE = 5.0
MAPPING_CAMERAS = ("wrist",)  # whose views enter the map (see the module's docstring)
REACH_PERCENTILE = 97.5  # of the points' horizontal distances from the centre: robust to speckle
UNCERTAINTY_SIGMAS = 2.0  # the centre's horizontal 1-sigma error, this many times, is added


@dataclass(frozen=True)
class Obstacle:
    """A perceived object that is not the target: an upright box in odom, axis-aligned."""

    name: str  # label and the order first seen: box#0, duck#1
    label: str
    centre: np.ndarray  # m, odom: the box's centre (half its height above the floor)
    half_extents: np.ndarray  # m: x, y, z

    @property
    def radius(self) -> float:
        """The horizontal distance from its centre to a corner of its box."""
        return float(np.hypot(*self.half_extents[:2]))

    def keepout(self) -> Keepout:
        """The object as Spot's own obstacle avoidance holds it: its box's circumcircle."""
        return Keepout(float(self.centre[0]), float(self.centre[1]), self.radius)

    def to_json(self) -> dict:
        return {
            "name": self.name,
            "label": self.label,
            "centre_odom": [round(float(v), 3) for v in self.centre],
            "half_extents_m": [round(float(v), 3) for v in self.half_extents],
        }


class ObstacleMap:
    """The tracks of the objects seen that are not the target, across every look of a run;
    `on_update` hears of every update that fused something (to tell Spot what it sees)."""

    def __init__(
        self,
        config: FusionConfig | None = None,
        *,
        on_update: Callable[[ObstacleMap], None] | None = None,
    ) -> None:
        self.config = config or FusionConfig()
        self.on_update = on_update
        self._tracks: list[ObjectTrack] = []
        self._unknown = UnknownCells()

    def update(self, measurements: Iterable[Measurement], cells: CellView | None = None) -> None:
        """Fuse measurements of objects other than the target, and a frame's verdict on the
        floor cells of unnamed things."""
        fused = False
        for measurement in measurements:
            self._track_for(measurement).update(measurement)
            fused = True
        if cells is not None:
            fused |= self._unknown.update(cells)
        if fused and self.on_update is not None:
            self.on_update(self)

    def keepouts(self, *, target: np.ndarray | None = None) -> list[Keepout]:
        """Every obstacle (less those on the `target`) as Spot's avoidance holds it."""
        return [o.keepout() for o in self.obstacles(target=target)]

    def obstacles(self, *, target: np.ndarray | None = None) -> list[Obstacle]:
        """Every tracked object as a box; with the `target`'s estimated centre, those centred
        on it are left out (the target under another label)."""
        found = []
        for index, track in enumerate(self._tracks):
            centre = track.position
            if target is not None and np.hypot(*(centre - target)[:2]) < SAME_AS_TARGET_M:
                continue
            found.append(Obstacle(f"{track.label}#{index}", track.label, *_box(track)))
        for index, (centre, half_extents) in enumerate(self._unknown.boxes(target=target)):
            found.append(Obstacle(f"unknown#{index}", "unknown", centre, half_extents))
        return found

    def _track_for(self, measurement: Measurement) -> ObjectTrack:
        same = [t for t in self._tracks if t.label == measurement.label]
        distances = [np.hypot(*(t.position - measurement.position)[:2]) for t in same]
        if distances and min(distances) < ASSOCIATION_M:
            return same[int(np.argmin(distances))]
        track = ObjectTrack(measurement.label, self.config)
        self._tracks.append(track)
        where = ", ".join(f"{v:.2f}" for v in measurement.position)
        log.info("perceived %s#%d at (%s)", measurement.label, len(self._tracks) - 1, where)
        return track


def measure_others(
    frame: CameraFrame,
    detections: Sequence[Detection],
    target_label: str,
    config: LocaliserConfig,
    *,
    registered: Registered | None = None,
) -> list[Measurement]:
    """Every detection of another class than the target's in a frame of a MAPPING_CAMERAS
    camera, localised (with the frame's `registered` depth, if already computed), less those
    floating above the floor (FLOATING_M) and those on bare floor (localise.BARE_FLOOR)."""
    others = (d for d in detections if d.label != target_label)
    found = (measure(frame, d.box_xyxy, d.label, config, registered=registered) for d in others)
    return [m for m in found if m is not None and m.reason != BARE_FLOOR and not floating(m)]


def floating(measurement: Measurement) -> bool:
    """All the measurement's depth points stand FLOATING_M or more above the floor."""
    points = measurement.points_odom
    if len(points) == 0:
        return False  # placed by its floor ray: standing on the floor by construction
    return float(np.percentile(points[:, 2], FLOATING_PERCENTILE)) - FLOOR_Z >= FLOATING_M


def _box(track: ObjectTrack) -> tuple[np.ndarray, np.ndarray]:
    """The centre and half extents of a track's upright box (see the module's docstring)."""
    centre = track.position
    height = max(2.0 * float(centre[2]), 0.0)
    views = [p for p in track.latest_points.values() if len(p)]
    reach = 0.0
    if views:
        points = np.vstack(views)
        height = max(height, float(np.percentile(points[:, 2], REACH_PERCENTILE)))
        distances = np.hypot(*(points[:, :2] - centre[:2]).T)
        reach = float(np.percentile(distances, REACH_PERCENTILE))
    sigma = float(np.sqrt(np.linalg.eigvalsh(track.covariance[:2, :2]).max()))
    half_width = max(reach, height / 2.0) + UNCERTAINTY_SIGMAS * sigma
    box_centre = np.array([centre[0], centre[1], height / 2.0])
    return box_centre, np.array([half_width, half_width, height / 2.0])
