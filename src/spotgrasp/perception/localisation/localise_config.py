"""What the localiser knows before it looks (localise.py): the depth sensor's noise,
each class's shape prior and size, and its robustness settings. Nothing here is measured by a
run; every number says where it comes from."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

FLOOR_Z = 0.0  # m: the odom frame's ground plane, which every object rests on (DESIGN §3.2)
MIN_PRIOR_SIGMA = 0.003  # m: no shape prior is known better than this, however small the object
# an object's size where the border hides it: 1-sigma of its scale (scenes and datasets draw
# 1 +- 20 %, uniform: perception/synth_scene.SCALE_JITTER)
HEIGHT_SPREAD = 0.12


@dataclass(frozen=True)
class ShapePrior:
    """Where a class's bounding-box centre lies relative to what a camera sees of it.

    Both are fractions of the object's height, so they hold at any scale. `surface_push_back`:
    from the centroid of the visible depth points to the centre, along the horizontal viewing
    direction. `contact_push_back`: from the nearest point where the object meets the floor.
    Calibrated once on clean renders with oracle boxes: each class at 8 yaws, 2-3 places in
    the wrist and front-left cameras' views (0.8-3.6 m), mean offset to the true centre.
    What stands in for a part the image border hides: `height` (m, at scale 1: its bounding
    box's) and `width_ratio`, the width of its box in an image over its height (mean and
    1-sigma over yaw: oracle boxes, the wrist camera 2.6 m away, 16 yaws, scale 1).
    """

    surface_push_back: float
    contact_push_back: float
    height: float
    width_ratio: tuple[float, float]
    visible_top: float = 0.95  # how high the points' top percentile reaches, x the true height
    fit_shape: bool = False  # fit the class's surface where depth shows it (`shape_fit`)


SHAPE_PRIORS: dict[str, ShapePrior] = {
    "teddy_bear": ShapePrior(0.136, 0.105, 0.284, (0.70, 0.064), visible_top=0.95, fit_shape=True),
    "duck": ShapePrior(0.194, 0.236, 0.128, (0.90, 0.12), visible_top=0.953),
    "mug": ShapePrior(0.198, 0.30, 0.124, (0.98, 0.16), visible_top=0.976),
    "box": ShapePrior(0.359, 0.57, 0.09, (1.91, 0.28), visible_top=1.0),
}
GENERIC_PRIOR = ShapePrior(0.2, 0.3, 0.15, (1.1, 0.3))  # an unknown label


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
    border_margin_px: float = 2.0  # a box edge this close to the image border is hidden by it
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


def horizontal_unit(vector: np.ndarray) -> np.ndarray:
    """The unit vector along `vector`'s floor projection: the direction a camera looks along."""
    flat = np.asarray(vector[:2], dtype=float)
    return flat / max(float(np.linalg.norm(flat)), 1e-9)


def prior_covariance(view: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """Diagonal covariance in (along the horizontal view, across it, up), rotated into odom."""
    sigma = np.maximum(sigma, MIN_PRIOR_SIGMA)
    axes = np.array([[view[0], view[1], 0.0], [-view[1], view[0], 0.0], [0.0, 0.0, 1.0]]).T
    return axes @ np.diag(sigma**2) @ axes.T
