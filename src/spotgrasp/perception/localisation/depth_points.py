"""Which of a frame's depth points belong to the object in a detection box: every depth pixel
registered to the image sensor (its lens and pose, then the image lens), those standing off the
floor by more than their noise, and the densest range mode (the object, not the background seen
past its edges). Also whether a box shows bare floor, and how much of a box the depth sensor
sees. The localiser (localise.py) and the map of unnamed objects (maps/unknown.py) share them.
"""

from __future__ import annotations

import numpy as np

from spotgrasp.perception.localisation.localise_config import FLOOR_Z, LocaliserConfig, ShapePrior
from spotgrasp.sim.cameras import CameraFrame

Registered = tuple[np.ndarray, np.ndarray, np.ndarray]  # odom points, image pixels, depths
OBJECT_FILL = 1 / 3  # the least share of its detection box an object's own pixels cover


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
    inside = in_box(pixels, box)
    points, depth = points[inside], depth[inside]
    origin = frame.depth_pose.position
    offsets = points - origin
    ranges, sigmas, above_floor = standing_off_floor(points, depth, origin, config)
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


def in_box(pixels: np.ndarray, box: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """Which image pixels fall inside the box, grown by `margin` of its size on each side."""
    x0, y0, x1, y1 = box
    mx, my = margin * (x1 - x0), margin * (y1 - y0)
    return (
        (pixels[:, 0] >= x0 - mx)
        & (pixels[:, 0] < x1 + mx)
        & (pixels[:, 1] >= y0 - my)
        & (pixels[:, 1] < y1 + my)
    )


def standing_off_floor(
    points: np.ndarray, depth: np.ndarray, origin: np.ndarray, config: LocaliserConfig
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each depth point's range from the sensor at `origin`, its range sigma, and whether it
    stands above the floor by more than its noise (`floor_clearance`)."""
    ranges, sigmas, clearance = floor_clearance(points, depth, origin, config)
    return ranges, sigmas, points[:, 2] - FLOOR_Z > clearance


def floor_clearance(
    points: np.ndarray, depth: np.ndarray, origin: np.ndarray, config: LocaliserConfig
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each depth point's range, its range sigma, and the height above the floor it must
    clear to be told from the floor: a floor point's noise lifts it only along its ray, so by
    sigma times the ray's drop."""
    offsets = points - origin
    ranges = np.linalg.norm(offsets, axis=1)
    # depth noise moves a point along its ray by sigma * range / depth
    sigmas = config.depth_noise_rel_sq * depth**2 * ranges / np.maximum(depth, 1e-6)
    drop = np.abs(offsets[:, 2]) / np.maximum(ranges, 1e-6)
    return ranges, sigmas, config.floor_margin + 2.5 * sigmas * drop


def shows_bare_floor(
    frame: CameraFrame,
    box: np.ndarray,
    prior: ShapePrior,
    config: LocaliserConfig,
    registered: Registered,
) -> bool:
    """Fewer than `min_points` of the box's depth points stand off the floor where an object of
    the class, covering OBJECT_FILL of its box, would have raised twice as many clear of the
    floor's noise: nothing stands in the box. Depth that is missing, too noisy to tell a low
    object from the floor, or too little (a duck's sliver at the image's edge) says nothing.
    The wrist detector read a blue floor tile at the image's corner as a box 0.2 m from the
    bear (configs/scene.yaml: its floor ray placed it there, and every grasp seen from where
    Spot stopped was barred: 13.8 s instead of 7.7 s); the map of other objects leaves such
    boxes out (obstacles.measure_others). The target's are kept: on a floor no detector was
    trained on, the bear's own box can show too little of it standing
    (configs/regression_search_step.yaml)."""
    points, pixels, depth = registered
    inside = in_box(pixels, box)
    points, depth = points[inside], depth[inside]
    _, _, clearance = floor_clearance(points, depth, frame.depth_pose.position, config)
    standing = np.count_nonzero(points[:, 2] - FLOOR_Z > clearance)
    # each point, were it on the object, would clear the floor's noise over this share of it
    clear_share = np.clip(1.0 - clearance / prior.height, 0.0, 1.0)
    expected = OBJECT_FILL * float(np.sum(clear_share))
    return standing < config.min_points and expected >= 2 * config.min_points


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
