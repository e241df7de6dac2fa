"""Fusing one object's measurements over time and across cameras into one estimate.

A Kalman filter on the object's position (it rests on the floor and moves only when pushed, so the
motion model is a slow random walk). Each measurement is gated on its Mahalanobis distance to the
current estimate, so one with a stale or wrong camera pose cannot drag the estimate away; a run of
rejected measurements that agree with each other means the object really is elsewhere (it was
pushed, or the track began on an outlier), and restarts the track from them.

Part of each measurement's error is a shape-prior error that repeats from frame to frame of the
same view (`ShapePrior`), so averaging frames does not shrink it: the reported covariance
keeps that part, pooled over the cameras that saw the object.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from spotgrasp.perception.localisation.depth_points import Registered
from spotgrasp.perception.localisation.floor_ray import azimuth_span
from spotgrasp.perception.localisation.localise import LocaliserConfig, Measurement, measure
from spotgrasp.perception.localisation.localise_config import GENERIC_PRIOR
from spotgrasp.perception.types import Detection
from spotgrasp.sim.cameras import CameraFrame

# A box of the target's class wider, at the range it was measured at, than TOO_WIDE times the
# class's widest upright width (its mean width-to-height ratio plus 3 sigma, at MAX_SCALE) is not
# the target: on the wide family's brown floor the wrist detector's search tiles read 0.7 m wide
# "bears" along the horizon (wide bench seed 1, scenes 1, 5, 6), where a 1.2x bear is <= 0.3 m.
TOO_WIDE = 2.0
MAX_SCALE = 1.2  # the largest bear any scene family draws (bench/wide.py BEAR_SCALE)


@dataclass(frozen=True)
class FusionConfig:
    gate_chi2: float = 16.27  # chi-square, 3 dof, p = 0.001: a consistent measurement passes
    drift_std: float = 0.002  # m per sqrt(s): how far an undisturbed object may seem to creep
    restart_after: int = 3  # consecutive rejected measurements that agree: the object is there
    voxel_m: float = 0.005  # accumulated object points are thinned to one per voxel
    max_points: int = 20000


class ObjectTrack:
    """The fused estimate of one object's centre in the odom frame."""

    def __init__(self, label: str, config: FusionConfig | None = None) -> None:
        self.label = label
        self.config = config or FusionConfig()
        self._mean: np.ndarray | None = None
        self._cov = np.zeros((3, 3))
        self._time = 0.0
        self._count = 0
        self._systematic: dict[str, np.ndarray] = {}
        self._pending: list[Measurement] = []
        self._points = np.zeros((0, 3))
        self.latest_points: dict[str, np.ndarray] = {}  # per camera, from its latest measurement
        self.accepted = 0
        self.rejected = 0
        self.restarts = 0

    @property
    def initialised(self) -> bool:
        return self._mean is not None

    @property
    def position(self) -> np.ndarray:
        if self._mean is None:
            raise ValueError(f"no estimate of {self.label} yet")
        return self._mean.copy()

    @property
    def covariance(self) -> np.ndarray:
        """Filter covariance plus the shape-prior error that frame averaging cannot remove."""
        if self._mean is None:
            raise ValueError(f"no estimate of {self.label} yet")
        return self._cov + self._unaveraged()

    @property
    def points(self) -> np.ndarray:
        """The object's foreground depth points (odom) from every accepted measurement."""
        return self._points.copy()

    def distance2(self, measurement: Measurement) -> float:
        """Squared Mahalanobis distance of a measurement from the estimate (0 before the first)."""
        if self._mean is None:
            return 0.0
        innovation = measurement.position - self._mean  # a still object: zero-mean random walk
        spread = self._predicted_cov(measurement.time) + self._unaveraged()
        return float(innovation @ np.linalg.solve(spread + measurement.covariance, innovation))

    def update(self, measurement: Measurement) -> bool:
        """Fuse a measurement; False when the gate rejects it."""
        if self._mean is None:
            self._start([measurement])
        elif self.distance2(measurement) <= self.config.gate_chi2:
            self._fuse(measurement)
            self._pending.clear()
            self.accepted += 1
        else:
            self.rejected += 1
            self._pending.append(measurement)
            return self._maybe_restart()
        return True

    def disturb(self, std_m: float) -> None:
        """The object may have been moved (a grasp closed on or beside it): widen the estimate
        by `std_m` so that the next views pass the gate and pull it to wherever the object
        went, and forget its old points, which no longer describe it. Without this a confident
        track (a few mm) rejects every view of a bear pushed 3 cm, and the next grasp goes
        where it was."""
        if self._mean is None:
            return
        self._cov = self._cov + std_m**2 * np.eye(3)
        self._points = np.zeros((0, 3))
        self.latest_points = {}
        self._pending.clear()

    def to_json(self) -> dict:
        cov = self.covariance
        return {
            "estimate_odom": [round(float(v), 4) for v in self.position],
            "std_m": [round(float(v), 4) for v in np.sqrt(np.diag(cov))],
            "covariance_odom": [[round(float(v), 7) for v in row] for row in cov],
            "accepted": self.accepted,
            "rejected": self.rejected,
            "restarts": self.restarts,
        }

    def _unaveraged(self) -> np.ndarray:
        """The repeating (shape-prior) error, pooled over cameras, that the filter averaged away.

        The filter treats every frame's error as independent; for N frames the repeating part
        S shrank to S / N in its covariance, so (1 - 1/N) S is added back.
        """
        if not self._systematic:
            return np.zeros((3, 3))
        information = sum(np.linalg.inv(s) for s in self._systematic.values())
        return (1.0 - 1.0 / self._count) * np.linalg.inv(information)

    def _predicted_cov(self, time: float) -> np.ndarray:
        elapsed = max(0.0, time - self._time)  # late frames are fused as if current
        return self._cov + self.config.drift_std**2 * elapsed * np.eye(3)

    def _fuse(self, measurement: Measurement) -> None:
        assert self._mean is not None
        prior = self._predicted_cov(measurement.time)
        gain = prior @ np.linalg.inv(prior + measurement.covariance)
        self._mean = self._mean + gain @ (measurement.position - self._mean)
        self._cov = (np.eye(3) - gain) @ prior
        self._cov = (self._cov + self._cov.T) / 2
        self._time = max(self._time, measurement.time)
        self._count += 1
        self._systematic[measurement.camera] = measurement.systematic
        self._add_points(measurement)

    def _start(self, measurements: list[Measurement]) -> None:
        first = measurements[0]
        self._mean, self._cov = first.position.copy(), first.covariance.copy()
        self._time, self._count = first.time, 1
        self._systematic = {first.camera: first.systematic}
        self._points = np.zeros((0, 3))
        self.latest_points = {}
        self._add_points(first)
        for measurement in measurements[1:]:
            self._fuse(measurement)
        self.accepted += len(measurements)
        self._pending.clear()

    def _maybe_restart(self) -> bool:
        """Restart from the pending measurements when enough of them agree with each other."""
        pending = self._pending[-self.config.restart_after :]
        if len(pending) < self.config.restart_after:
            return False
        information = sum(np.linalg.inv(m.covariance) for m in pending)
        mean = np.linalg.solve(
            information, sum(np.linalg.solve(m.covariance, m.position) for m in pending)
        )
        for m in pending:
            offset = m.position - mean
            if offset @ np.linalg.solve(m.covariance, offset) > self.config.gate_chi2:
                return False
        self.rejected -= len(pending)
        self.restarts += 1
        self._start(pending)
        return True

    def _add_points(self, measurement: Measurement) -> None:
        if len(measurement.points_odom) == 0:
            return
        self.latest_points[measurement.camera] = measurement.points_odom
        merged = np.vstack([self._points, measurement.points_odom])
        kept = first_in_each_voxel(merged, self.config.voxel_m)
        self._points = merged[kept][-self.config.max_points :]


def first_in_each_voxel(points: np.ndarray, voxel: float) -> np.ndarray:
    """Indices, ascending, of the first point in each occupied voxel: what
    `np.unique(cells, axis=0, return_index=True)` gives, without its sort of whole rows as
    records (the point cloud's largest cost per frame, issue 25)."""
    cells = np.floor(points / voxel)
    order = np.lexsort(cells.T)  # stable: a voxel's points stay in index order
    ordered = cells[order]
    starts = np.ones(len(order), dtype=bool)
    starts[1:] = np.any(ordered[1:] != ordered[:-1], axis=1)
    return np.sort(order[starts])


def best_measurement(
    frame: CameraFrame,
    detections: Sequence[Detection],
    track: ObjectTrack,
    config: LocaliserConfig,
    *,
    registered: Registered | None = None,
) -> Measurement | None:
    """Localise the track's class; with several boxes, the one nearest the estimate (else the
    highest score), less those `too_wide` to be it. `registered`: the frame's registered depth,
    if already computed."""
    candidates = sorted(
        (d for d in detections if d.label == track.label), key=lambda d: -float(d.score)
    )
    measurements = [
        m
        for d in candidates
        if (m := measure(frame, d.box_xyxy, d.label, config, registered=registered))
        and not too_wide(frame, m, config)
    ]
    if not measurements:
        return None
    if not track.initialised:
        return measurements[0]
    return min(measurements, key=track.distance2)


def too_wide(frame: CameraFrame, measurement: Measurement, config: LocaliserConfig) -> bool:
    """The measurement's box is too wide for its class at the range it was measured at."""
    prior = config.priors.get(measurement.label, GENERIC_PRIOR)
    ratio, spread = prior.width_ratio
    widest = TOO_WIDE * MAX_SCALE * prior.height * (ratio + 3.0 * spread)
    reach = float(np.hypot(*(measurement.position - frame.image_pose.position)[:2]))
    return azimuth_span(frame, measurement.box_xyxy) * reach > widest
