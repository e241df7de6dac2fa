"""From a camera frame and a detection box to the object's centre in odom, with a covariance.

Depth is registered to the image sensor properly: every depth pixel is back-projected with the
depth sensor's own lens and pose, moved into the image sensor's optical frame and projected with
the image lens (pinhole or fisheye), so a box drawn on the image selects the depth points that
really fall in it, whatever the two sensors' resolutions and offset. Floor and background are then
removed (the floor by height, the background by keeping the densest range mode). Where the depth
is good enough to show the object's shape, the class's surface is fitted to the points
(`shape_fit`); else the centre is placed behind the visible surface by a shape prior. Where the
box's lowest ray meets the floor refines that estimate along the view (it matters far away, where
one frame's depth noise is centimetres). Without usable depth the viewing rays through the box
are intersected with the floor the object rests on, with a larger covariance.

The estimated point is the object's bounding-box centre (its body frame in `World.object_pose`):
the object rests on the floor, so its centre is half its height up, and its footprint centre lies
where the fitted surface puts it, or behind the visible surface by a fraction of that height
(`ShapePrior`). Ground truth never enters.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from spotgrasp.geometry import Pose
from spotgrasp.perception.shape_fit import fit_centre, surface_model
from spotgrasp.sim.cameras import CameraFrame

Method = Literal["depth", "floor_ray"]
FLOOR_Z = 0.0  # m: the odom frame's ground plane, which every object rests on (DESIGN §3.2)
MIN_PRIOR_SIGMA = 0.003  # m: no shape prior is known better than this, however small the object
MIN_RAY_DROP = 0.02  # a floor ray must point down at least this much (unit-vector z) to be used


@dataclass(frozen=True)
class ShapePrior:
    """Where a class's bounding-box centre lies relative to what a camera sees of it.

    Both are fractions of the object's height, so they hold at any scale. `surface_push_back`:
    from the centroid of the visible depth points to the centre, along the horizontal viewing
    direction. `contact_push_back`: from the nearest point where the object meets the floor.
    Calibrated once on clean renders with oracle boxes: each class at 8 yaws, 2-3 places in
    the wrist and front-left cameras' views (0.8-3.6 m), mean offset to the true centre.
    """

    surface_push_back: float
    contact_push_back: float
    visible_top: float = 0.95  # how high the points' top percentile reaches, x the true height
    fit_shape: bool = False  # fit the class's surface where depth shows it (`shape_fit`)


SHAPE_PRIORS: dict[str, ShapePrior] = {
    "teddy_bear": ShapePrior(
        surface_push_back=0.136, contact_push_back=0.105, visible_top=0.95, fit_shape=True
    ),
    "duck": ShapePrior(surface_push_back=0.194, contact_push_back=0.236, visible_top=0.953),
    "mug": ShapePrior(surface_push_back=0.198, contact_push_back=0.30, visible_top=0.976),
    "box": ShapePrior(surface_push_back=0.359, contact_push_back=0.57, visible_top=1.0),
}
GENERIC_PRIOR = ShapePrior(surface_push_back=0.2, contact_push_back=0.3)  # an unknown label


@dataclass(frozen=True)
class LocaliserConfig:
    """Sensor model and robustness settings; depth noise as `sim.cameras.DepthNoise` (FACTS §1)."""

    depth_noise_rel_sq: float = 0.0075  # 1/m: depth sigma = k z^2, 1.5% at 2 m (FACTS §1)
    noise_cell_px: int = 8  # correlation length of the correlated half of the depth noise
    noise_correlated_share: float = 0.5
    floor_margin: float = 0.015  # m: points this close to the floor (+ 2.5 sigma) are floor
    min_points: int = 25  # fewer foreground points than this is "no usable depth"
    min_depth_coverage: float = 0.8  # share of the box that the depth sensor must see
    top_percentile: float = 98.0  # of the points' heights: the object's top, robust to speckle
    border_margin_px: float = 2.0  # a box this close to the image border is cut off
    box_sigma_px: float = 2.0  # 1-sigma error of each box edge (detector or mask rounding)
    # 1-sigma error of the shape prior (along the view, across it, up), m per m of object height;
    # from the spread of the calibration renders.
    surface_prior_sigma: tuple[float, float, float] = (0.035, 0.03, 0.03)
    contact_prior_sigma: tuple[float, float, float] = (0.15, 0.07, 0.08)
    # The shape fit runs while the points' median depth noise is below this (a bear 1.6 m from
    # a front camera); beyond, noise hides the shape and the fit is worse than the prior.
    shape_fit_max_noise: float = 0.02
    # A fitted centre lies bias x sigma^2 too near (along the view) and too low, sigma the points'
    # median depth noise: noise and the sensor's holes take more of the far and low surface.
    # What error stays grows with sigma too: its 1-sigma (along the view, across it, up) per m of
    # sigma. Both calibrated on scenes apart from the benchmark's: `spotgrasp bench shape-fit`
    # (bench/results/shape_fit.md).
    shape_fit_noise_bias: tuple[float, float] = (40.6, 17.4)  # 1/m
    shape_fit_sigma: tuple[float, float, float] = (0.44, 0.34, 0.29)
    # The box's floor contact refines a depth estimate unless they disagree by more than this
    # (chi-square, 1 dof: 3 sigma), when the object's bottom is likely hidden (`with_contact`).
    contact_gate_chi2: float = 9.0
    priors: dict[str, ShapePrior] = field(default_factory=lambda: dict(SHAPE_PRIORS))


@dataclass(frozen=True)
class Measurement:
    """One camera's estimate of an object's centre, in the odom frame."""

    camera: str
    time: float
    label: str
    box_xyxy: np.ndarray
    position: np.ndarray  # odom, m: the object's bounding-box centre
    covariance: np.ndarray  # 3 x 3, m^2
    systematic: np.ndarray  # the part of `covariance` that repeats in every frame of this view
    method: Method
    reason: str  # why this method: "depth", or what was wrong with the depth
    origin: np.ndarray  # the sensor the estimate was seen from (for drawing the viewing ray)
    range_m: float  # from the image sensor to the estimate
    height_m: float  # the object's estimated height above the floor
    points_odom: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # foreground
    yaw: float | None = None  # rad, odom: the object's heading, where its shape was fitted
    point_sigma_m: float = 0.0  # median depth noise of the foreground points

    def to_json(self) -> dict:
        return {
            "camera": self.camera,
            "time": round(self.time, 4),
            "method": self.method,
            "reason": self.reason,
            "position_odom": [round(float(v), 4) for v in self.position],
            "std_m": [round(float(v), 4) for v in np.sqrt(np.diag(self.covariance))],
            "range_m": round(self.range_m, 3),
            "points": len(self.points_odom),
            "yaw": None if self.yaw is None else round(self.yaw, 3),
        }


def measure(
    frame: CameraFrame,
    box_xyxy: np.ndarray,
    label: str,
    config: LocaliserConfig | None = None,
    *,
    registered: Registered | None = None,
) -> Measurement | None:
    """Localise the object in `box_xyxy` (raw image pixels). `registered`: the frame's
    `registered_depth`, when several boxes of one frame are localised (it is most of the work).

    None when the box touches the image border (the object is cut off) or, without depth, when
    its rays do not meet the floor.
    """
    config = config or LocaliserConfig()
    box = np.asarray(box_xyxy, dtype=float).reshape(4)
    lens = frame.image_intrinsics
    margin = config.border_margin_px
    if (
        box[0] < margin
        or box[1] < margin
        or box[2] > lens.width - margin
        or box[3] > lens.height - margin
    ):
        return None  # cut off by the image border: neither its outline nor its centroid holds
    prior = config.priors.get(label, GENERIC_PRIOR)
    fallback = floor_ray_estimate(frame, box, prior, config)
    reason = "depth"
    if fallback is not None and depth_coverage(frame, box, fallback.range_m) < (
        config.min_depth_coverage
    ):
        reason = "box outside the depth sensor's view"
    else:
        points, sigmas = foreground_points(frame, box, config, registered=registered)
        if len(points) >= config.min_points:
            estimate = surface_estimate(frame, box, label, points, sigmas, prior, config)
            return estimate if fallback is None else with_contact(estimate, fallback, config)
        reason = "no usable depth in the box"
    if fallback is None:
        return None
    return Measurement(
        camera=frame.camera,
        time=frame.time,
        label=label,
        box_xyxy=box,
        position=fallback.position,
        covariance=fallback.covariance,
        systematic=fallback.covariance,  # a still object gives the same box, so the same error
        method="floor_ray",
        reason=reason,
        origin=frame.image_pose.position,
        range_m=fallback.range_m,
        height_m=fallback.height_m,
    )


Registered = tuple[np.ndarray, np.ndarray, np.ndarray]  # odom points, image pixels, depths


def registered_depth(frame: CameraFrame) -> Registered:
    """Every valid depth pixel as an odom point, its image-sensor pixel and its depth (m)."""
    lens = frame.depth_intrinsics
    rows, cols = np.nonzero(frame.depth_mm)
    depth = frame.depth_mm[rows, cols].astype(float) / 1000.0
    in_depth = lens.back_project(np.stack([cols + 0.5, rows + 0.5], axis=1), depth)
    image_from_depth = frame.image_pose.inverse() @ frame.depth_pose
    in_image = image_from_depth.apply(in_depth)
    ahead = in_image[:, 2] > 0
    pixels = frame.image_intrinsics.project(in_image[ahead])
    return frame.depth_pose.apply(in_depth[ahead]), pixels, depth[ahead]


def foreground_points(
    frame: CameraFrame,
    box: np.ndarray,
    config: LocaliserConfig,
    *,
    registered: Registered | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The object's depth points in odom and each point's range sigma (m)."""
    points, pixels, depth = registered or registered_depth(frame)
    inside = (
        (pixels[:, 0] >= box[0])
        & (pixels[:, 0] < box[2])
        & (pixels[:, 1] >= box[1])
        & (pixels[:, 1] < box[3])
    )
    points, depth = points[inside], depth[inside]
    origin = frame.depth_pose.position
    offsets = points - origin
    ranges = np.linalg.norm(offsets, axis=1)
    # depth noise moves a point along its ray by sigma * range / depth
    sigmas = config.depth_noise_rel_sq * depth**2 * ranges / np.maximum(depth, 1e-6)
    drop = np.abs(offsets[:, 2]) / np.maximum(ranges, 1e-6)
    above_floor = points[:, 2] - FLOOR_Z > config.floor_margin + 2.5 * sigmas * drop
    points, sigmas, ranges = points[above_floor], sigmas[above_floor], ranges[above_floor]
    if len(points) < config.min_points:
        return points, sigmas
    keep = _range_mode(ranges, box, frame, config)
    # The height test above keeps a low object point more often when noise moved it up, i.e.
    # towards the camera, which biases the centroid. Keep only pixels chosen by geometry alone:
    # their ray stays clear of the floor until well past the object's range.
    reach = float(np.median(ranges[keep]))
    clear_to = reach + 5.0 * config.depth_noise_rel_sq * reach**2
    units = offsets[above_floor] / ranges[:, None]
    clear = origin[2] + clear_to * units[:, 2] > FLOOR_Z + config.floor_margin
    if np.count_nonzero(keep & clear) >= config.min_points:  # else small and far: accept the bias
        keep &= clear
    return points[keep], sigmas[keep]


def _range_mode(
    ranges: np.ndarray, box: np.ndarray, frame: CameraFrame, config: LocaliserConfig
) -> np.ndarray:
    """Points in the densest range mode: the object, not the background seen past its edges."""
    sigma = config.depth_noise_rel_sq * float(np.median(ranges)) ** 2
    width = max(0.02, sigma)
    edges = np.arange(ranges.min(), ranges.max() + 2 * width, width)
    counts = np.convolve(np.histogram(ranges, edges)[0], [1, 2, 1], mode="same")
    peak = edges[np.argmax(counts)] + width / 2
    lens = frame.image_intrinsics
    size = peak * np.hypot((box[2] - box[0]) / lens.fx, (box[3] - box[1]) / lens.fy)
    half = 0.6 * size + 2.5 * sigma  # the object's own depth extent plus noise
    for _ in range(2):  # re-centre on the median of the mode
        keep = np.abs(ranges - peak) < half
        peak = float(np.median(ranges[keep]))
    return np.abs(ranges - peak) < half


def surface_estimate(
    frame: CameraFrame,
    box: np.ndarray,
    label: str,
    points: np.ndarray,
    sigmas: np.ndarray,
    prior: ShapePrior,
    config: LocaliserConfig,
) -> Measurement:
    """Centre half the object's height up: where its fitted shape puts it, else behind the
    foreground points' centroid by the shape prior."""
    centroid = points.mean(axis=0)
    top = float(np.percentile(points[:, 2], config.top_percentile)) - FLOOR_Z
    height = max(top / prior.visible_top, 0.02)
    origin = frame.depth_pose.position
    view = horizontal_unit(centroid - origin)
    position = np.array([*(centroid[:2] + view * prior.surface_push_back * height), height / 2])
    systematic = _prior_covariance(view, np.asarray(config.surface_prior_sigma) * height)
    noise = float(np.median(sigmas))
    model = surface_model(label) if prior.fit_shape else None
    fit = None
    if model is not None and noise < config.shape_fit_max_noise:
        fit = fit_centre(model, points, sigmas, origin, position, height)
    if fit is not None:
        along, up = config.shape_fit_noise_bias
        height = fit.height
        position = fit.centre + noise**2 * np.array([*(view * along), up])
        systematic = _prior_covariance(view, np.asarray(config.shape_fit_sigma) * noise)
    # Noise: half of it is correlated over cells of noise_cell_px^2 depth pixels.
    share = config.noise_correlated_share
    cells = max(1.0, len(points) / config.noise_cell_px**2)
    mean_sigma = float(np.sqrt(np.mean(sigmas**2) * (share / cells + (1 - share) / len(points))))
    ray = (centroid - origin) / np.linalg.norm(centroid - origin)
    covariance = mean_sigma**2 * np.outer(ray, ray) + systematic
    return Measurement(
        camera=frame.camera,
        time=frame.time,
        label=label,
        box_xyxy=box,
        position=position,
        covariance=covariance,
        systematic=systematic,
        method="depth",
        reason="depth",
        origin=frame.image_pose.position,
        range_m=float(np.linalg.norm(position - frame.image_pose.position)),
        height_m=height,
        points_odom=points,
        yaw=None if fit is None else fit.yaw,
        point_sigma_m=noise,
    )


def with_contact(
    estimate: Measurement, contact: FloorRayEstimate, config: LocaliserConfig
) -> Measurement:
    """The depth estimate refined along the view by where the box meets the floor.

    Far away, half of one frame's depth noise is shared by the few noise cells the object covers,
    so its range stays uncertain by centimetres however many points it has; the box's lowest ray
    still places the footprint along the view, independently of that noise. A scalar Kalman
    update on the horizontal view component weighs the two by their variances, so near the camera,
    where depth is precise, the box hardly counts. Skipped when the two disagree: the object's
    bottom may be hidden behind something, and then the ray meets the floor elsewhere.
    """
    view = np.array([*horizontal_unit(estimate.position - estimate.origin), 0.0])
    contact_var = float(view @ contact.covariance @ view)
    total_var = float(view @ estimate.covariance @ view) + contact_var
    innovation = float(view @ (contact.position - estimate.position))
    if innovation**2 > config.contact_gate_chi2 * total_var:
        return estimate
    gain = estimate.covariance @ view / total_var
    keep = np.eye(3) - np.outer(gain, view)

    def updated(covariance: np.ndarray) -> np.ndarray:
        return keep @ covariance @ keep.T + contact_var * np.outer(gain, gain)

    position = estimate.position + gain * innovation
    return replace(
        estimate,
        position=position,
        covariance=updated(estimate.covariance),
        systematic=updated(estimate.systematic),  # a still object's box, so its error, repeats
        range_m=float(np.linalg.norm(position - estimate.origin)),
    )


@dataclass(frozen=True)
class FloorRayEstimate:
    position: np.ndarray
    covariance: np.ndarray
    range_m: float
    height_m: float


def floor_ray_estimate(
    frame: CameraFrame, box: np.ndarray, prior: ShapePrior, config: LocaliserConfig
) -> FloorRayEstimate | None:
    """The object's centre from where the box's lowest viewing ray meets the floor.

    The box's edge whose ray points most steeply down is its bottom in an upright view (this
    works on Spot's rolled raw images too); its ray meets the floor where the object stands, and
    the opposite edge's ray gives the height. Box-edge errors are propagated numerically.
    """
    centre = _floor_centre(frame.image_pose, frame, box, prior)
    if centre is None:
        return None
    position, height = centre
    jacobian = np.zeros((3, 4))
    for i in range(4):
        nudged = box.copy()
        nudged[i] += 1.0
        moved = _floor_centre(frame.image_pose, frame, nudged, prior)
        if moved is None:
            return None
        jacobian[:, i] = moved[0] - position
    view = horizontal_unit(position - frame.image_pose.position)
    covariance = config.box_sigma_px**2 * jacobian @ jacobian.T
    covariance += _prior_covariance(view, np.asarray(config.contact_prior_sigma) * height)
    distance = float(np.linalg.norm(position - frame.image_pose.position))
    return FloorRayEstimate(position, covariance, distance, height)


def _floor_centre(
    pose: Pose, frame: CameraFrame, box: np.ndarray, prior: ShapePrior
) -> tuple[np.ndarray, float] | None:
    x0, y0, x1, y1 = box
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    midpoints = np.array([[cx, y0], [cx, y1], [x0, cy], [x1, cy]])
    rays = pose.rotation.apply(frame.image_intrinsics.rays(midpoints))
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    bottom = int(np.argmin(rays[:, 2]))
    top = bottom ^ 1  # edges come in opposite pairs: (0, 1) and (2, 3)
    if rays[bottom, 2] > -MIN_RAY_DROP:
        return None
    origin = pose.position
    contact = origin + rays[bottom] * (FLOOR_Z - origin[2]) / rays[bottom, 2]
    view = horizontal_unit(contact - origin)
    normal = np.array([*view, 0.0])
    reach = np.dot(contact - origin, normal) / max(np.dot(rays[top], normal), 1e-6)
    height = max(float(origin[2] + reach * rays[top, 2]) - FLOOR_Z, 0.02)
    xy = contact[:2] + view * prior.contact_push_back * height
    return np.array([*xy, FLOOR_Z + height / 2]), height


def depth_coverage(frame: CameraFrame, box: np.ndarray, distance: float) -> float:
    """Share of the box that the depth sensor sees, for an object about `distance` away."""
    u = np.linspace(box[0], box[2], 7)
    v = np.linspace(box[1], box[3], 7)
    grid = np.stack(np.meshgrid(u, v), axis=-1).reshape(-1, 2)
    rays = frame.image_intrinsics.rays(grid)
    points = rays / np.linalg.norm(rays, axis=1, keepdims=True) * distance
    in_depth = (frame.depth_pose.inverse() @ frame.image_pose).apply(points)
    lens = frame.depth_intrinsics
    ahead = in_depth[:, 2] > 0
    pixels = lens.project(in_depth[ahead])
    seen = (
        (pixels[:, 0] >= 0)
        & (pixels[:, 0] < lens.width)
        & (pixels[:, 1] >= 0)
        & (pixels[:, 1] < lens.height)
    )
    return float(np.count_nonzero(seen)) / len(grid)


def horizontal_unit(vector: np.ndarray) -> np.ndarray:
    """The unit vector along `vector`'s floor projection: the direction a camera looks along."""
    flat = np.asarray(vector[:2], dtype=float)
    return flat / max(float(np.linalg.norm(flat)), 1e-9)


def _prior_covariance(view: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """Diagonal covariance in (along the horizontal view, across it, up), rotated into odom."""
    sigma = np.maximum(sigma, MIN_PRIOR_SIGMA)
    axes = np.array([[view[0], view[1], 0.0], [-view[1], view[0], 0.0], [0.0, 0.0, 1.0]]).T
    return axes @ np.diag(sigma**2) @ axes.T
