"""An object's centre from the part of its surface a depth camera sees, by fitting its shape.

A shape prior (`ShapePrior`) puts the centre a fixed fraction of the height behind the
visible points, whichever way the object faces; for a bear that is up to 1.5 cm off as it turns
(its legs stick out in front). Where the depth is good enough to show the shape, the points are
matched instead to the class's surface model, the catalogue's own mesh (what a real system would
have as the object's scan): for every yaw, the part of the surface that faces the camera is pulled
onto the points by a few point-to-plane ICP steps that solve for its place on the floor and its
size (the object rests on the floor, so its height fixes its centre's), and the yaw whose surface
fits best gives the centre and the heading. Only the class's shape is known in advance, never
where an object is or how it is turned.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
from scipy.spatial import cKDTree

from spotgrasp.geometry import conjugate, rotate, rotation_matrix, yaw_quaternion
from spotgrasp.sim.cameras import DepthNoise
from spotgrasp.sim.objects import CATALOGUE, surface_samples

AZIMUTH_STEP = np.radians(10.0)  # yaw hypotheses, and the views the surface is prepared for
ELEVATION_STEP = np.radians(15.0)
ELEVATIONS = 6  # 0-75 degrees down onto the object: Spot's cameras and the arm's, but top-down
SURFACE_SAMPLES = 12000
ZBUFFER_CELL = 0.006  # m: a few surface samples per cell, finer than the bear's detail
SELF_OCCLUSION = 0.01  # m: surface this far behind the nearest in its z-buffer cell is hidden
GRAZING_COS = DepthNoise().grazing_cos  # the depth sensor loses surface seen this obliquely
MODEL_SIGMA = 0.005  # m: how far the mesh's VHACD hulls stray from what is rendered
COARSE_POINTS, FINE_POINTS = 100, 300  # points matched when ranking yaws, and when refining
COARSE_STEPS, FINE_STEPS = 1, 8  # ICP steps per yaw in each stage
REFINED_YAWS = 3  # the best-ranked yaws refined with every point
MIN_INLIERS = 10
INLIER_SIGMAS = 3.0  # a point farther than this from the surface counts as an outlier
SCALE_RANGE = 0.2  # the fitted size stays this close to the one the points' top gave


@dataclass(frozen=True)
class SurfaceModel:
    """A class's visible surface from every prepared view direction, at scale 1."""

    height: float
    views: tuple[tuple[cKDTree, ...], ...]  # [azimuth][elevation], body frame
    normals: tuple[tuple[np.ndarray, ...], ...]  # each view's unit normals, as its tree's points


@dataclass(frozen=True)
class ShapeFit:
    centre: np.ndarray  # odom, m: the object's bounding-box centre
    height: float  # m: the fitted surface's height (the object rests on the floor)
    yaw: float  # rad, odom: the body frame's heading


@cache
def surface_model(label: str) -> SurfaceModel | None:
    """The class's prepared surface (built once per class, ~1 s), None for an unknown class."""
    if label not in CATALOGUE:
        return None
    points, normals = surface_samples(label, SURFACE_SAMPLES, np.random.default_rng(0))
    azimuths = np.arange(0.0, 2 * np.pi - 1e-9, AZIMUTH_STEP)
    seen = [
        [_visible(points, normals, azimuth, k * ELEVATION_STEP) for k in range(ELEVATIONS)]
        for azimuth in azimuths
    ]
    return SurfaceModel(
        height=float(np.ptp(points[:, 2])),
        views=tuple(tuple(cKDTree(points[s]) for s in row) for row in seen),
        normals=tuple(tuple(normals[s] for s in row) for row in seen),
    )


def _visible(
    points: np.ndarray, normals: np.ndarray, azimuth: float, elevation: float
) -> np.ndarray:
    """Which surface points a distant camera in this direction (body frame) sees: a z-buffer."""
    towards = np.array(
        [
            np.cos(azimuth) * np.cos(elevation),
            np.sin(azimuth) * np.cos(elevation),
            np.sin(elevation),
        ]
    )
    right = np.cross(towards, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(towards, right)
    depth = -(points @ towards)
    cells = np.floor(np.stack([points @ right, points @ up], axis=1) / ZBUFFER_CELL).astype(int)
    cells -= cells.min(axis=0)
    # one integer per cell: np.unique over rows (axis=0) sorts structured rows, 10x slower
    _, cell_of = np.unique(cells[:, 0] * (cells[:, 1].max() + 1) + cells[:, 1], return_inverse=True)
    nearest = np.full(cell_of.max() + 1, np.inf)
    np.minimum.at(nearest, cell_of.ravel(), depth)
    seen = depth <= nearest[cell_of.ravel()] + SELF_OCCLUSION
    seen &= np.abs(normals @ towards) > GRAZING_COS
    return seen


def fit_centre(
    model: SurfaceModel,
    points: np.ndarray,
    sigmas: np.ndarray,
    origin: np.ndarray,
    start: np.ndarray,
    height: float,
) -> ShapeFit | None:
    """Fit the class's surface to an object's depth points (odom).

    `sigmas`: each point's depth noise (m); `origin`: the depth sensor; `start` and `height`: the
    prior's centre and the points' height, where every yaw's alignment begins. None when no yaw
    keeps enough points on the surface.
    """
    scale = height / model.height
    offsets = start - origin
    azimuth = float(np.arctan2(offsets[1], offsets[0]))
    elevation = float(np.arctan2(-offsets[2], np.linalg.norm(offsets[:2])))
    level = int(np.clip(round(elevation / ELEVATION_STEP), 0, ELEVATIONS - 1))
    tolerance = INLIER_SIGMAS * np.sqrt(sigmas**2 + MODEL_SIGMA**2)
    coarse = _spread_subset(len(points), COARSE_POINTS)
    ranked = []
    for index in range(len(model.views)):
        fit = _align(
            model,
            index,
            level,
            azimuth,
            points[coarse],
            tolerance[coarse],
            start,
            scale,
            COARSE_STEPS,
        )
        if fit is not None:
            ranked.append((fit[1], index))
    fine = _spread_subset(len(points), FINE_POINTS)
    fits = []
    for _, index in sorted(ranked)[:REFINED_YAWS]:
        fit = _align(
            model, index, level, azimuth, points[fine], tolerance[fine], start, scale, FINE_STEPS
        )
        if fit is not None:
            fits.append((fit[1], fit[0], _yaw(azimuth, index)))
    if not fits:
        return None
    _, (centre, scale), yaw = min(fits, key=lambda f: f[0])
    return ShapeFit(centre=centre, height=scale * model.height, yaw=yaw)


def _yaw(azimuth: float, view: int) -> float:
    """The object's yaw that puts the camera (seen along `azimuth`) at view `view` of its body."""
    return float((azimuth + np.pi - view * AZIMUTH_STEP) % (2 * np.pi))


def _align(
    model: SurfaceModel,
    view: int,
    level: int,
    azimuth: float,
    points: np.ndarray,
    tolerance: np.ndarray,
    start: np.ndarray,
    scale: float,
    steps: int,
) -> tuple[tuple[np.ndarray, float], float] | None:
    """(Centre, scale) and the truncated mean squared distance after `steps` ICP steps at one
    yaw; each step solves for the centre's floor position and the size together."""
    tree = model.views[view][level]
    turn = yaw_quaternion(_yaw(azimuth, view))  # body -> odom
    odom_from_body, body_from_odom = rotation_matrix(turn), rotation_matrix(conjugate(turn))
    lift = np.array([0.0, 0.0, model.height / 2])  # the body frame rests on the floor

    def match(centre: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        distances, nearest = tree.query(rotate(body_from_odom, points - centre) / scale)
        distances *= scale
        return distances, nearest, distances < tolerance

    normals = model.normals[view][level]
    centre, guess = start.copy(), scale
    for _ in range(steps):
        _, nearest, inliers = match(centre, scale)
        if np.count_nonzero(inliers) < MIN_INLIERS:
            return None
        # Point to plane: n . (point - (x, y, 0) - scale * (rotated model point + lift)) = 0,
        # linear in x, y and scale; signed, so noise either side of a curved surface cancels.
        seen = points[inliers]
        model_points = rotate(odom_from_body, tree.data[nearest[inliers]]) + lift
        facing = rotate(odom_from_body, normals[nearest[inliers]])
        design = np.column_stack([facing[:, :2], np.sum(facing * model_points, axis=1)])
        target = np.sum(facing * seen, axis=1)
        x, y, fitted = np.linalg.lstsq(design, target, rcond=None)[0]
        scale = float(np.clip(fitted, (1 - SCALE_RANGE) * guess, (1 + SCALE_RANGE) * guess))
        centre = np.array([x, y, scale * model.height / 2])
    distances, _, inliers = match(centre, scale)
    if np.count_nonzero(inliers) < MIN_INLIERS:
        return None
    return (centre, scale), float(np.mean(np.minimum(distances, tolerance) ** 2))


def _spread_subset(count: int, most: int) -> np.ndarray:
    """At most `most` indices spread evenly over `count` points (deterministic)."""
    return np.unique(np.linspace(0, count - 1, min(count, most)).astype(int))
