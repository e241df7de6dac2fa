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

The object's depth points are depth_points.py's, the floor rays floor_ray.py's, the sensor model,
shape priors and class sizes localise_config.py's. A box the image border cuts (border.py) is
measured from what is visible: its depth points, and its floor contact while its bottom edge is in
view. What the border hides is the class's nominal size: its height where the top or a side is cut
(at least what is seen), its width where a side is, each with its spread in the covariance, which so
grows along what the border hides. The shape is fitted only to a view cut at the bottom (its top and
sides seen): a part of the bear fits many places.

The estimated point is the object's bounding-box centre (its body frame in `World.object_pose`):
the object rests on the floor, so its centre is half its height up, and its footprint centre lies
where the fitted surface puts it, or behind the visible surface by a fraction of that height
(`ShapePrior`). Ground truth never enters.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from spotgrasp.perception.localisation.border import NO_CUT, cut_edges, cut_names
from spotgrasp.perception.localisation.depth_points import (
    Registered,
    depth_coverage,
    foreground_points,
    registered_depth,
    shows_bare_floor,
)
from spotgrasp.perception.localisation.floor_ray import (
    FloorRayEstimate,
    bottom_edge,
    floor_ray_estimate,
    height_covariance,
    hidden_side,
    hides_height,
    side_edges,
)
from spotgrasp.perception.localisation.localise_config import (
    FLOOR_Z,
    GENERIC_PRIOR,
    HEIGHT_SPREAD,
    LocaliserConfig,
    ShapePrior,
    horizontal_unit,
    prior_covariance,
)
from spotgrasp.perception.localisation.shape_fit import fit_centre, surface_model
from spotgrasp.sim.cameras import CAMERAS, CameraFrame

Method = Literal["depth", "floor_ray"]
# The depth sensor's far limit cuts an object whose points reach it within this many noise sigmas
# (`past_depth_range`): about 3.75 m from the wrist camera, whose depth ends at 4 m (FACTS §1)
RANGE_CUT_SIGMAS = 2.5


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
    cut_by: tuple[str, ...] = ()  # the image borders that cut the box (`border.EDGE_NAMES`)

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
            "cut_by": list(self.cut_by),
        }


def measure(
    frame: CameraFrame,
    box_xyxy: np.ndarray,
    label: str,
    config: LocaliserConfig | None = None,
    *,
    registered: Registered | None = None,
) -> Measurement | None:
    """Localise the object in `box_xyxy` (raw image pixels), cut by the image border or not.
    `registered`: the frame's `registered_depth`, when several boxes of one frame are localised
    (it is most of the work).

    None when, without depth, its rays do not meet the floor or the border hides its bottom.
    Placed by its floor ray where the depth shows bare floor (`shows_bare_floor`), its reason
    says so: BARE_FLOOR.
    """
    config = config or LocaliserConfig()
    box = np.asarray(box_xyxy, dtype=float).reshape(4)
    cut = cut_edges(box, frame.image_intrinsics, config.border_margin_px)
    prior = config.priors.get(label, GENERIC_PRIOR)
    fallback = floor_ray_estimate(frame, box, prior, config, cut)
    reason = "depth"
    if fallback is not None and depth_coverage(frame, box, fallback.range_m) < (
        config.min_depth_coverage
    ):
        reason = "box outside the depth sensor's view"
    else:
        registered = registered or registered_depth(frame)
        points, sigmas = foreground_points(frame, box, config, registered=registered)
        if len(points) >= config.min_points:
            estimate = surface_estimate(frame, box, label, points, sigmas, prior, config, cut)
            estimate = past_depth_range(estimate, frame, config)
            return estimate if fallback is None else with_contact(estimate, fallback, config)
        reason = "no usable depth in the box"
        if shows_bare_floor(frame, box, prior, config, registered):
            reason = BARE_FLOOR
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
        cut_by=cut_names(cut),
    )


BARE_FLOOR = "bare floor in the box"  # a floor-ray measurement's reason (`shows_bare_floor`)


def surface_estimate(
    frame: CameraFrame,
    box: np.ndarray,
    label: str,
    points: np.ndarray,
    sigmas: np.ndarray,
    prior: ShapePrior,
    config: LocaliserConfig,
    cut: np.ndarray = NO_CUT,
) -> Measurement:
    """Centre half the object's height up: where its fitted shape puts it, else behind the
    foreground points' centroid by the shape prior; what the border `cut` hides from the class's
    nominal size."""
    centroid = points.mean(axis=0)
    top = float(np.percentile(points[:, 2], config.top_percentile)) - FLOOR_Z
    height = max(top / prior.visible_top, 0.02)
    bottom = bottom_edge(frame, box)
    height_hidden = hides_height(cut, 1 if bottom is None else bottom)
    if height_hidden:  # what is seen is the least it can be
        height = max(height, prior.height)
    origin = frame.depth_pose.position
    view = horizontal_unit(centroid - origin)
    position = np.array([*(centroid[:2] + view * prior.surface_push_back * height), height / 2])
    systematic = prior_covariance(view, np.asarray(config.surface_prior_sigma) * height)
    if height_hidden:
        systematic += height_covariance(view, prior.surface_push_back, HEIGHT_SPREAD * height)
    if bottom is not None and cut[list(side_edges(bottom))].any():
        shift, across_var = hidden_side(frame, box, cut, bottom, prior, position, config)
        position += shift
        systematic += across_var
    noise = float(np.median(sigmas))
    model = surface_model(label) if prior.fit_shape else None
    fit = None
    if model is not None and noise < config.shape_fit_max_noise and not height_hidden:
        fit = fit_centre(model, points, sigmas, origin, position, height)
    if fit is not None:
        along, up = config.shape_fit_noise_bias
        height = fit.height
        position = fit.centre + noise**2 * np.array([*(view * along), up])
        systematic = prior_covariance(view, np.asarray(config.shape_fit_sigma) * noise)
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
        cut_by=cut_names(cut),
    )


def past_depth_range(
    estimate: Measurement, frame: CameraFrame, config: LocaliserConfig
) -> Measurement:
    """A depth estimate of an object whose points reach the depth sensor's far limit, made
    honest: the sensor keeps only the points whose noisy depth falls inside the limit, the near
    ones, so their centroid lies too near, by up to a noise sigma there (measured: 5-7 cm at
    4 m from the wrist camera). That sigma more along the view lets the floor contact
    (`with_contact`) place it along the view."""
    far = CAMERAS[frame.camera].depth_range[1]
    k = config.depth_noise_rel_sq
    if estimate.range_m + RANGE_CUT_SIGMAS * k * estimate.range_m**2 < far:
        return estimate
    view = np.array([*horizontal_unit(estimate.position - estimate.origin), 0.0])
    extra = (k * far**2) ** 2 * np.outer(view, view)
    return replace(
        estimate,
        covariance=estimate.covariance + extra,
        systematic=estimate.systematic + extra,  # a still object's points are cut alike
        reason="depth cut by its far limit",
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
