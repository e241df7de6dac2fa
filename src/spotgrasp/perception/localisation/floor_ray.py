"""Where a detection box's viewing rays meet the floor, and what its edges say when the image
border cuts it (perception/localisation/border.py).

The box's lowest ray meets the floor where the object stands; the opposite edge's ray gives its
height. A box the border cuts has edges that say nothing: a hidden top or side gives the class's
height (at least what is seen), a hidden side is completed from the class's width, each with its
spread in the covariance; a hidden bottom leaves no floor contact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from spotgrasp.perception.localisation.border import NO_CUT, completed_box
from spotgrasp.perception.localisation.localise_config import (
    FLOOR_Z,
    HEIGHT_SPREAD,
    LocaliserConfig,
    ShapePrior,
    horizontal_unit,
    prior_covariance,
)
from spotgrasp.sim.cameras import CameraFrame

MIN_RAY_DROP = 0.02  # a floor ray must point down at least this much (unit-vector z) to be used


@dataclass(frozen=True)
class FloorRayEstimate:
    position: np.ndarray
    covariance: np.ndarray
    range_m: float
    height_m: float


def floor_ray_estimate(
    frame: CameraFrame,
    box: np.ndarray,
    prior: ShapePrior,
    config: LocaliserConfig,
    cut: np.ndarray = NO_CUT,
) -> FloorRayEstimate | None:
    """The object's centre from where the box's lowest viewing ray meets the floor.

    The box's edge whose ray points most steeply down is its bottom in an upright view (this
    works on Spot's rolled raw images too); its ray meets the floor where the object stands, and
    the opposite edge's ray gives the height. Box-edge errors are propagated numerically. Of a
    box the border `cut`s: None when the bottom is hidden (where it stands is unseen); a hidden
    top or side gives the class's height (at least what is seen), a hidden side is completed
    from its width (`border.completed_box`), each with its spread.
    """
    bottom = bottom_edge(frame, box)
    if bottom is None or cut[bottom]:
        return None
    height_hidden = hides_height(cut, bottom)
    first = _floor_centre(frame, box, bottom, prior, height_hidden)
    if first is None:
        return None
    box, sigmas = _completed(frame, box, cut, bottom, prior, first, config)
    centre = _floor_centre(frame, box, bottom, prior, height_hidden)
    if centre is None:
        return None
    position, height = centre
    jacobian = np.zeros((3, 4))
    for i in range(4):
        nudged = box.copy()
        nudged[i] += 1.0
        moved = _floor_centre(frame, nudged, bottom, prior, height_hidden)
        if moved is None:
            return None
        jacobian[:, i] = moved[0] - position
    view = horizontal_unit(position - frame.image_pose.position)
    covariance = jacobian @ np.diag(sigmas**2) @ jacobian.T
    covariance += prior_covariance(view, np.asarray(config.contact_prior_sigma) * height)
    if height_hidden:
        covariance += height_covariance(view, prior.contact_push_back, HEIGHT_SPREAD * height)
    distance = float(np.linalg.norm(position - frame.image_pose.position))
    return FloorRayEstimate(position, covariance, distance, height)


def _edge_rays(frame: CameraFrame, box: np.ndarray) -> np.ndarray:
    """Unit odom rays through the midpoints of the box's edges y0, y1, x0, x1."""
    x0, y0, x1, y1 = box
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    midpoints = np.array([[cx, y0], [cx, y1], [x0, cy], [x1, cy]])
    rays = frame.image_pose.rotation.apply(frame.image_intrinsics.rays(midpoints))
    return rays / np.linalg.norm(rays, axis=1, keepdims=True)


def azimuth_span(frame: CameraFrame, box: np.ndarray) -> float:
    """The box's horizontal angular width (rad): the widest azimuth between its edges' rays.
    Upright or rolled (Spot's raw images), the rays through its upright sides set it."""
    rays = _edge_rays(frame, box)
    azimuths = np.arctan2(rays[:, 1], rays[:, 0])
    spread = np.abs(azimuths[:, None] - azimuths[None, :])
    return float(np.max(np.minimum(spread, 2.0 * np.pi - spread)))


def bottom_edge(frame: CameraFrame, box: np.ndarray) -> int | None:
    """The box's edge whose ray points most steeply down (its bottom upright), None when no
    edge's ray points down enough to meet the floor."""
    rays = _edge_rays(frame, box)
    bottom = int(np.argmin(rays[:, 2]))
    return None if rays[bottom, 2] > -MIN_RAY_DROP else bottom


def _floor_centre(
    frame: CameraFrame, box: np.ndarray, bottom: int, prior: ShapePrior, height_hidden: bool
) -> tuple[np.ndarray, float] | None:
    rays = _edge_rays(frame, box)
    top = bottom ^ 1  # edges come in opposite pairs: (0, 1) and (2, 3)
    if rays[bottom, 2] > -MIN_RAY_DROP:
        return None
    origin = frame.image_pose.position
    contact = origin + rays[bottom] * (FLOOR_Z - origin[2]) / rays[bottom, 2]
    view = horizontal_unit(contact - origin)
    normal = np.array([*view, 0.0])
    reach = np.dot(contact - origin, normal) / max(np.dot(rays[top], normal), 1e-6)
    height = max(float(origin[2] + reach * rays[top, 2]) - FLOOR_Z, 0.02)
    if height_hidden:
        height = max(height, prior.height)
    xy = contact[:2] + view * prior.contact_push_back * height
    return np.array([*xy, FLOOR_Z + height / 2]), height


def _completed(
    frame: CameraFrame,
    box: np.ndarray,
    cut: np.ndarray,
    bottom: int,
    prior: ShapePrior,
    centre: tuple[np.ndarray, float],
    config: LocaliserConfig,
) -> tuple[np.ndarray, np.ndarray]:
    """The box completed across a hidden side for an object at `centre` (position, height),
    and each coordinate's 1-sigma in pixels."""
    sides = side_edges(bottom)
    lens = frame.image_intrinsics
    focal = lens.fx if sides == (2, 3) else lens.fy
    position, height = centre
    px_per_m = focal / float(np.linalg.norm(position - frame.image_pose.position))
    ratio, spread = prior.width_ratio
    width = (ratio * height * px_per_m, float(np.hypot(spread, ratio * HEIGHT_SPREAD)) * height)
    return completed_box(box, cut, sides, (width[0], width[1] * px_per_m), config.box_sigma_px)


def hides_height(cut: np.ndarray, bottom: int) -> bool:
    """Whether the border may hide the object's top: it cuts the box's top or a side (a side
    cut can take the head and leave a lower part)."""
    return bool(cut[bottom ^ 1] or cut[list(side_edges(bottom))].any())


def side_edges(bottom: int) -> tuple[int, int]:
    """The two edges across the view of a box whose bottom edge is `bottom`."""
    return (2, 3) if bottom < 2 else (0, 1)


def hidden_side(
    frame: CameraFrame,
    box: np.ndarray,
    cut: np.ndarray,
    bottom: int,
    prior: ShapePrior,
    position: np.ndarray,
    config: LocaliserConfig,
) -> tuple[np.ndarray, np.ndarray]:
    """How far a depth estimate moves across the view when the border hides a side of its box
    (its centre lies where the completed box's does, not at the visible points'), and the
    covariance that adds: half the completed edge's error, across the view."""
    height = 2 * (position[2] - FLOOR_Z)
    completed, sigmas = _completed(frame, box, cut, bottom, prior, (position, height), config)
    origin = frame.image_pose.position
    distance = float(np.linalg.norm(position - origin))
    rays = [_centre_ray(frame, b) for b in (box, completed)]
    view = horizontal_unit(position - origin)
    across = np.array([-view[1], view[0], 0.0])
    shift = across * float(across @ (rays[1] - rays[0])) * distance
    lens = frame.image_intrinsics
    focal = lens.fx if bottom < 2 else lens.fy
    hidden = sigmas > config.box_sigma_px
    sigma = 0.5 * float(np.max(sigmas[hidden], initial=0.0)) * distance / focal
    return shift, sigma**2 * np.outer(across, across)


def _centre_ray(frame: CameraFrame, box: np.ndarray) -> np.ndarray:
    """The unit odom ray through a box's centre."""
    centre = np.array([[(box[0] + box[2]) / 2, (box[1] + box[3]) / 2]])
    ray = frame.image_pose.rotation.apply(frame.image_intrinsics.rays(centre))[0]
    return ray / np.linalg.norm(ray)


def height_covariance(view: np.ndarray, push_back: float, sigma: float) -> np.ndarray:
    """The centre's covariance from an unknown height (1-sigma `sigma`): it moves the centre up
    by half of it and back along the view by `push_back` of it."""
    slope = np.array([*(view * push_back), 0.5])
    return sigma**2 * np.outer(slope, slope)
