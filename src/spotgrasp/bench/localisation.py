"""Localisation benchmark: the report's Table 5.3 done better.

Error and spread against distance for each camera over randomised scenes (object yaw, bearing
within the camera's view, distance jitter, floor texture), each with realistic depth noise; and the
fused error once Spot's cameras see the object. The renderer is deterministic, so for a still
object only the depth noise differs between frames: each scene is rendered once and its depth noise
redrawn `draws` times with the simulator's own noise model (`sim.cameras.noisy_depth`), which makes
1000 measurements of a still object cheap. The report's localiser (9 depth pixels at the box
centre, box scaled to the depth image, no registration) runs on the same frames as a baseline.

Boxes come from a detector, or are oracle boxes (segmentation masks) when none is given; the
report says which. Truth is the object's bounding-box centre, used only to score.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from spotgrasp.config import DEFAULT_CAMERA_RATE, SceneConfig, parse_scene
from spotgrasp.perception.detection.oracle import ORACLE_BOXES
from spotgrasp.perception.localisation.fusion import ObjectTrack
from spotgrasp.perception.localisation.localise import (
    LocaliserConfig,
    Measurement,
    horizontal_unit,
    measure,
)
from spotgrasp.perception.types import BoxSource, DetectFn
from spotgrasp.sim.cameras import CAMERAS, CameraFrame, CameraName, DepthNoise, sensor_depth_mm
from spotgrasp.sim.world import World

TARGET = "teddy_bear"
# Camera-to-object distances (m): in the look pose the wrist camera cuts off a bear nearer than
# ~1.8 m and its depth ends at 4 m; Spot's front depth covers 0.3-4 m (FACTS §1, §2).
DISTANCES: dict[CameraName, tuple[float, ...]] = {
    "wrist": (1.8, 2.0, 2.5, 3.0, 3.5),
    "spot_left": (0.8, 1.0, 1.2, 1.5, 2.0),
    "spot_right": (0.8, 1.2, 1.5),
}
BEARING_SPREAD = {"wrist": 0.15, "spot_left": 0.35, "spot_right": 0.35}  # rad either side
DISTANCE_JITTER = 0.05  # relative
FLOORS = ("checker_blue.png", None)
FUSED_FRAMES = 10  # per camera, for the fused estimate
CHI2_3DOF_95 = 7.815  # a 95% ellipsoid holds an error with this squared Mahalanobis distance
Progress = Callable[[str], None]


def bench_localisation(
    *,
    scenes: int = 10,
    draws: int = 100,
    fused_scenes: int = 20,
    seed: int = 0,
    boxes: BoxSource = ORACLE_BOXES,
    progress: Progress = lambda _: None,
) -> dict:
    """Every number of the benchmark, with boxes from `boxes` (oracle boxes by default)."""
    rng = np.random.default_rng(seed)
    cells = []
    for camera, distances in DISTANCES.items():
        for distance in distances:
            progress(f"{camera} at {distance} m")
            rows = [_one_still_object(camera, distance, draws, rng, boxes) for _ in range(scenes)]
            cells.append(_summarise(camera, distance, [r for r in rows if r is not None], scenes))
    progress("fused")
    fused = [_fused_scene(rng, boxes) for _ in range(fused_scenes)]
    return {
        "benchmark": "localisation",
        "boxes": boxes.name,
        "estimated_point": "bounding-box centre (World.object_pose)",
        "seed": seed,
        "scenes_per_cell": scenes,
        "draws_per_scene": draws,
        "depth_noise": dataclasses.asdict(DepthNoise()),
        "cells": cells,
        "fused": _summarise_fused([f for f in fused if f is not None], fused_scenes),
    }


def localisation_table(report: dict) -> str:
    lines = [
        "# Localisation: error and spread vs distance (the report's Table 5.3)",
        "",
        f"Boxes: {report['boxes']}. Truth: {report['estimated_point']}. Seed {report['seed']};"
        f" {report['scenes_per_cell']} randomised scenes x {report['draws_per_scene']} depth-noise",
        "draws per row (measurements of a still object). Error: 3D distance to the truth.",
        "Spread: RMS over scenes of the 3D spread of one still object's estimates, / distance.",
        "In 95%: share of errors inside the measurement's own 95% covariance ellipsoid.",
        "Report's method: 9 depth pixels at the scaled box centre, same frames.",
        "",
        "| camera | distance m | n | depth share | median cm | p95 cm | median % | spread % "
        "| in 95% | report's median cm | report's spread % | report's depth share |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for c in report["cells"]:
        if not c["measurements"]:
            lines.append(
                f"| {c['camera']} | {c['distance_m']} | 0 | – | – | – | – | – | – | – | – |"
            )
            continue
        lines.append(
            f"| {c['camera']} | {c['distance_m']} | {c['measurements']} "
            f"| {c['depth_share']:.2f} | {100 * c['median_error_m']:.2f} "
            f"| {100 * c['p95_error_m']:.2f} | {c['median_relative_error_pct']:.2f} "
            f"| {c['relative_spread_pct']:.2f} | {c['in_95_ellipsoid']:.2f} "
            f"| {_number(c['baseline_median_error_m'], 100)} "
            f"| {_number(c['baseline_relative_spread_pct'], 1)} | {c['baseline_depth_share']:.2f} |"
        )
    f = report["fused"]
    lines += [
        "",
        f"Fused ({f['frames_per_camera']} frames per camera from every camera that measures it,"
        f" object {f['distance_range_m'][0]}-{f['distance_range_m'][1]} m ahead of Spot,"
        f" {f['scenes']} scenes, {f['missed']} missed): median {100 * f['median_error_m']:.2f} cm,"
        f" p95 {100 * f['p95_error_m']:.2f} cm, max {100 * f['max_error_m']:.2f} cm;"
        f" in its 95% ellipsoid {f['in_95_ellipsoid']:.2f}; cameras used: {f['cameras_used']}.",
    ]
    return "\n".join(lines) + "\n"


def _number(value: float | None, scale: float) -> str:
    return "–" if value is None else f"{scale * value:.1f}"


def redraw_depth_noise(
    clean: CameraFrame, camera: CameraName, rng: np.random.Generator
) -> CameraFrame:
    """The same frame with a fresh draw of the realistic depth noise, as `World.capture` adds it."""
    depth_mm = sensor_depth_mm(clean.depth_mm / 1000.0, camera, DepthNoise(), rng)
    return dataclasses.replace(clean, depth_mm=depth_mm)


def report_method(frame: CameraFrame, box: np.ndarray) -> np.ndarray | None:
    """The report's localiser: the box centre scaled to the depth image, the mean of the 3 x 3
    depth pixels there, back-projected with the depth sensor's lens and pose."""
    image, lens = frame.image_intrinsics, frame.depth_intrinsics
    u = (box[0] + box[2]) / 2 * lens.width / image.width
    v = (box[1] + box[3]) / 2 * lens.height / image.height
    col, row = int(u), int(v)
    patch = frame.depth_mm[max(row - 1, 0) : row + 2, max(col - 1, 0) : col + 2]
    valid = patch[patch > 0]
    if len(valid) == 0:
        return None
    depth = float(valid.mean()) / 1000.0
    return frame.depth_pose.apply(lens.back_project(np.array([[u, v]]), [depth]))[0]


def _scene(x: float, y: float, yaw: float, floor: str | None, seed: int) -> SceneConfig:
    return parse_scene(
        {
            "name": "localisation_bench",
            "seed": seed,
            "objects": [{"name": "target", "class": TARGET, "x": x, "y": y, "yaw": yaw}],
            "target": "target",
            "noise": {"base_tracking": "none", "depth": "none"},  # noise redrawn per frame
            "floor": {"texture": floor},
        }
    )


def _camera_axis(camera: CameraName) -> tuple[np.ndarray, float]:
    """The camera's position and optical-axis azimuth with Spot at its start pose."""
    with World(_scene(6.0, 3.0, 0.0, None, 0), settle=False) as world:
        pose = world.robot.link_pose(CAMERAS[camera].image_link)
    axis = pose.rotation.apply([0.0, 0.0, 1.0])
    return pose.position, float(np.arctan2(axis[1], axis[0]))


def _one_still_object(
    camera: CameraName,
    distance: float,
    draws: int,
    rng: np.random.Generator,
    boxes: BoxSource,
    config: LocaliserConfig | None = None,
) -> dict | None:
    origin, azimuth = _camera_axis(camera)
    bearing = azimuth + rng.uniform(-1, 1) * BEARING_SPREAD[camera]
    reach = distance * (1 + rng.uniform(-1, 1) * DISTANCE_JITTER)
    ground = np.sqrt(max(reach**2 - (origin[2] - 0.14) ** 2, 0.1))  # bear centre ~0.14 m up
    x, y = origin[:2] + ground * np.array([np.cos(bearing), np.sin(bearing)])
    floor = FLOORS[int(rng.integers(len(FLOORS)))]
    scene = _scene(
        float(x), float(y), float(rng.uniform(0, 2 * np.pi)), floor, int(rng.integers(1e6))
    )
    with World(scene) as world:
        clean = world.capture(camera, segmentation=boxes.needs_masks)
        found = [d for d in boxes.make(world)(clean) if d.label == TARGET]
        truth = world.object_pose("target").position
    if not found:
        return None
    box = max(found, key=lambda d: d.score).box_xyxy
    measurements, baseline = [], []
    for _ in range(draws):
        frame = redraw_depth_noise(clean, camera, rng)
        measurements.append(measure(frame, box, TARGET, config))
        baseline.append(report_method(frame, box))
    return {
        "truth": truth,
        "range": float(np.linalg.norm(truth - clean.image_pose.position)),
        "measurements": [m for m in measurements if m is not None],
        "baseline": [b for b in baseline if b is not None],
    }


def _nees(m: Measurement, truth: np.ndarray) -> float:
    error = m.position - truth
    return float(error @ np.linalg.solve(m.covariance, error))


def _spread(estimates: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((estimates - estimates.mean(axis=0)) ** 2, axis=1))))


def _summarise(camera: str, distance: float, rows: list[dict], scenes: int) -> dict:
    errors, relative, nees, depth, spreads, base_errors, base_spreads = [], [], [], [], [], [], []
    base_tries = 0
    for row in rows:
        ms, truth, reach = row["measurements"], row["truth"], row["range"]
        if not ms:
            continue
        e = [float(np.linalg.norm(m.position - truth)) for m in ms]
        errors += e
        relative += [100 * v / reach for v in e]
        nees += [_nees(m, truth) for m in ms]
        depth += [m.method == "depth" for m in ms]
        spreads.append(100 * _spread(np.array([m.position for m in ms])) / reach)
        base_tries += len(ms)
        if row["baseline"]:
            base = np.array(row["baseline"])
            base_errors += list(np.linalg.norm(base - truth, axis=1))
            base_spreads.append(100 * _spread(base) / reach)
    cell = {
        "camera": camera,
        "distance_m": distance,
        "scenes": scenes,
        "measured_scenes": len(rows),
    }
    if not errors:
        return {**cell, "measurements": 0}
    return {
        **cell,
        "measurements": len(errors),
        "depth_share": float(np.mean(depth)),
        "median_error_m": float(np.median(errors)),
        "p95_error_m": float(np.percentile(errors, 95)),
        "median_relative_error_pct": float(np.median(relative)),
        "relative_spread_pct": float(np.sqrt(np.mean(np.square(spreads)))),
        "in_95_ellipsoid": float(np.mean(np.array(nees) < CHI2_3DOF_95)),
        "baseline_median_error_m": float(np.median(base_errors)) if base_errors else None,
        "baseline_depth_share": len(base_errors) / max(base_tries, 1),  # else no depth there
        "baseline_relative_spread_pct": float(np.sqrt(np.mean(np.square(base_spreads))))
        if base_spreads
        else None,
    }


FUSED_AHEAD = (1.1, 1.6)  # m ahead of Spot's centre: inside both front cameras' crossed views


def _fused_scene(rng: np.random.Generator, boxes: BoxSource) -> dict | None:
    """Fuse FUSED_FRAMES noisy frames from every camera that sees an object just ahead of Spot."""
    x = rng.uniform(*FUSED_AHEAD)
    y = rng.uniform(-0.3, 0.3)
    floor = FLOORS[int(rng.integers(len(FLOORS)))]
    scene = _scene(x, y, float(rng.uniform(0, 2 * np.pi)), floor, int(rng.integers(1e6)))
    track = ObjectTrack(TARGET, None)
    used: set[str] = set()
    with World(scene) as world:
        detect: DetectFn = boxes.make(world)
        truth = world.object_pose("target").position
        clean = {name: world.capture(name, segmentation=boxes.needs_masks) for name in DISTANCES}
        best = {}
        for name, frame in clean.items():
            found = [d for d in detect(frame) if d.label == TARGET]
            if found:
                best[name] = max(found, key=lambda d: d.score).box_xyxy
    for k in range(FUSED_FRAMES):
        for name, box in best.items():
            frame = dataclasses.replace(
                redraw_depth_noise(clean[name], name, rng), time=k / DEFAULT_CAMERA_RATE
            )
            measurement = measure(frame, box, TARGET, LocaliserConfig())
            if measurement is not None and track.update(measurement):
                used.add(name)
    if not track.initialised:
        return None
    error = track.position - truth
    return {
        "error": float(np.linalg.norm(error)),
        "nees": float(error @ np.linalg.solve(track.covariance, error)),
        "cameras": sorted(used),
        "rejected": track.rejected,
    }


def _summarise_fused(rows: list[dict], scenes: int) -> dict:
    errors = [r["error"] for r in rows]
    used: dict[str, int] = {}
    for r in rows:
        key = "+".join(r["cameras"])
        used[key] = used.get(key, 0) + 1
    return {
        "scenes": scenes,
        "missed": scenes - len(rows),
        "frames_per_camera": FUSED_FRAMES,
        "distance_range_m": list(FUSED_AHEAD),
        "median_error_m": float(np.median(errors)) if errors else None,
        "p95_error_m": float(np.percentile(errors, 95)) if errors else None,
        "max_error_m": float(np.max(errors)) if errors else None,
        "in_95_ellipsoid": float(np.mean([r["nees"] < CHI2_3DOF_95 for r in rows]))
        if rows
        else None,
        "rejected_per_scene": float(np.mean([r["rejected"] for r in rows])) if rows else None,
        "cameras_used": used,
    }


# Where the shape fit runs (its points' depth noise under `shape_fit_max_noise`): Spot's cameras.
SHAPE_FIT_DISTANCES: dict[CameraName, tuple[float, ...]] = {
    "spot_left": (0.8, 1.0, 1.2, 1.5),
    "spot_right": (0.8, 1.2, 1.5),
}


def calibrate_shape_fit(
    *, scenes: int = 16, draws: int = 8, seed: int = 100, progress: Progress = lambda _: None
) -> dict:
    """The shape fit's bias against depth noise and its remaining error (`LocaliserConfig`'s
    `shape_fit_noise_bias` and `shape_fit_sigma`), measured with the correction off on scenes of
    their own seed: the benchmark's scenes (seed 0) never tune what it scores."""
    config = dataclasses.replace(LocaliserConfig(), shape_fit_noise_bias=(0.0, 0.0))
    rng = np.random.default_rng(seed)
    noise, errors = [], []
    for camera, distances in SHAPE_FIT_DISTANCES.items():
        for distance in distances:
            progress(f"{camera} at {distance} m")
            for _ in range(scenes):
                row = _one_still_object(camera, distance, draws, rng, ORACLE_BOXES, config)
                for m in row["measurements"] if row is not None else []:
                    if m.yaw is not None:
                        noise.append(m.point_sigma_m)
                        errors.append(_view_components(m, row["truth"]))
    if not noise:
        raise RuntimeError("no measurement was fitted: the calibration has nothing to measure")
    noise, errors = np.array(noise), np.array(errors)
    # error = -bias * noise^2 (+ what stays): least squares through the origin, per component
    power = noise**2
    bias = -(power @ errors) / (power @ power)
    residual = errors + np.outer(power, bias)
    # residual^2 = (k * noise)^2: least squares through the origin, per component
    sigma = np.sqrt((power @ residual**2) / (power @ power))
    shipped = LocaliserConfig()
    return {
        "benchmark": "shape_fit_calibration",
        "seed": seed,
        "scenes_per_distance": scenes,
        "draws_per_scene": draws,
        "distances_m": {k: list(v) for k, v in SHAPE_FIT_DISTANCES.items()},
        "fits": len(noise),
        "point_sigma_m": [float(np.min(noise)), float(np.max(noise))],
        "noise_bias": [round(float(bias[0]), 2), round(float(bias[2]), 2)],
        "sigma_per_noise": [round(float(v), 2) for v in sigma],
        "shipped_noise_bias": list(shipped.shape_fit_noise_bias),
        "shipped_sigma_per_noise": list(shipped.shape_fit_sigma),
        "across_bias": round(float(bias[1]), 2),
    }


def shape_fit_table(report: dict) -> str:
    return (
        "# Shape-fit calibration (LocaliserConfig.shape_fit_noise_bias, shape_fit_sigma)\n\n"
        f"Oracle boxes, seed {report['seed']}, {report['scenes_per_distance']} scenes x"
        f" {report['draws_per_scene']} depth-noise draws per distance {report['distances_m']};"
        f" {report['fits']} fitted measurements, point noise"
        f" {100 * report['point_sigma_m'][0]:.2f}-{100 * report['point_sigma_m'][1]:.2f} cm.\n"
        "Bias (1/m): the fitted centre lies bias x sigma^2 too near the camera (along the view)"
        " and too low, sigma the points' median depth noise; error per noise: the 1-sigma error"
        " that stays, per m of sigma (along, across, up).\n\n"
        "| | noise bias (along, up) | across bias | error per noise (along, across, up) |\n"
        "| --- | --- | --- | --- |\n"
        f"| measured | {report['noise_bias']} | {report['across_bias']}"
        f" | {report['sigma_per_noise']} |\n"
        f"| shipped | {report['shipped_noise_bias']} | - | {report['shipped_sigma_per_noise']} |\n"
    )


def _view_components(m: Measurement, truth: np.ndarray) -> np.ndarray:
    """The error of `m` along the horizontal view, across it and up (m)."""
    view = horizontal_unit(m.points_odom.mean(axis=0) - m.origin)
    error = m.position - truth
    return np.array([error[:2] @ view, view[0] * error[1] - view[1] * error[0], error[2]])
