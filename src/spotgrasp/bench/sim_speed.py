"""How fast the simulator runs a scene, and what each camera's period costs: the physics, the
renders, the detectors on them (`spotgrasp bench sim`)."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from spotgrasp.config import SceneConfig
from spotgrasp.inprocess.runs import run_scene_tour
from spotgrasp.provenance import machine_info
from spotgrasp.record import Recorder
from spotgrasp.sim.cameras import (
    CAMERA_NAMES,
    CAMERAS,
    CameraName,
    DepthNoise,
    camera_buffers,
    metres,
    sensor_depth_mm,
    sensor_image,
)
from spotgrasp.sim.world import World

if TYPE_CHECKING:
    from spotgrasp.perception.detection.detector import Detector

IMAGE_SIZES = ("consumer", "sensor")  # scene key cameras.images: the detector's size, the sensor's
# (renderer, images, light.shadows) per set of runs: EGL with shadows asked for draws the shadow
# map it drew into every image before sim/egl_shadows.py, so its rows are the "before" in the
# same run
RENDERINGS = (
    ("egl", "consumer", False),
    ("egl", "consumer", True),
    ("egl", "sensor", False),
    ("tiny", "consumer", False),
    ("tiny", "sensor", False),
)
# Camera rates (Hz) per run: physics and control only, the wrist camera alone as while walking up,
# then every camera at 5 Hz and at 15 Hz.
CAMERA_SETS = {
    "off": {"wrist": 0.0, "spot_left": 0.0, "spot_right": 0.0},
    "wrist 5 Hz": {"wrist": 5.0, "spot_left": 0.0, "spot_right": 0.0},
    "all 5 Hz": {"wrist": 5.0, "spot_left": 5.0, "spot_right": 5.0},
    "all 15 Hz": {"wrist": 15.0, "spot_left": 15.0, "spot_right": 15.0},
}

BREAKDOWN_REPEATS = 15  # timings per stage; the median is reported


def bench_sim_speed(
    scene: SceneConfig, *, duration: float, progress: Callable[[str], None] = lambda _: None
) -> dict:
    """Real-time factor of `spotgrasp scene` (recording off) per rendering (RENDERINGS) and
    camera rate, and where one camera period's time goes."""
    # torch's native libraries load before the first EGL world (Mesa's LLVM): torchvision
    # imported after one crashes the process
    detectors = _shipped_detectors()
    rows = []
    for renderer, images, shadows in RENDERINGS:
        for label, rates in CAMERA_SETS.items():
            progress(f"{renderer} renderer, {images} images, shadows {shadows}, cameras {label}")
            configured = scene.model_copy(
                update={
                    "sim": scene.sim.model_copy(update={"renderer": renderer}),
                    "cameras": scene.cameras.model_copy(update={**rates, "images": images}),
                    "light": scene.light.model_copy(update={"shadows": shadows}),
                }
            )
            result = run_scene_tour(configured, duration=duration, recorder=Recorder.disabled())
            if result.renderer != renderer:  # EGL asked for, not available: do not mislabel
                continue
            rows.append(
                {
                    "renderer": renderer,
                    "images": images,
                    "shadows": shadows,
                    "cameras": label,
                    "frames": result.frames,
                    "sim_s": duration,
                    "wall_s": round(result.wall_time_s, 3),
                    "real_time_factor": round(result.real_time_factor, 3),
                }
            )
    progress("camera period breakdown")
    return {
        "benchmark": "sim_speed",
        "scene": scene.name,
        "seed": scene.seed,
        **machine_info(),
        "runs": rows,
        "breakdown_ms": camera_period_breakdown(scene, detectors),
    }


def camera_period_breakdown(
    scene: SceneConfig, detectors: dict[str, Detector], *, repeats: int = BREAKDOWN_REPEATS
) -> dict:
    """Median milliseconds of each stage of one camera period (every camera once) in the
    settled scene, with images at the consumer's and at the sensor's size: the render and
    read-back of each sensor, turning the buffers into images (colour conversion, the fisheye
    remap, depth in metres), the depth noise, and detection with `detectors` (by profile)."""
    from spotgrasp.perception.datasets.data import profile_of

    with World(scene) as world:
        return {
            images: {
                camera: _camera_period(
                    world, camera, images, detectors[profile_of(camera)], repeats
                )
                for camera in CAMERA_NAMES
            }
            for images in IMAGE_SIZES
        }


def _shipped_detectors() -> dict[str, Detector]:
    from spotgrasp.perception.detection.detector import Detector

    return {name: Detector.load(name) for name in ("wrist", "spot")}


def _camera_period(
    world: World, camera: CameraName, images: str, detector: Detector, repeats: int
) -> dict[str, float]:
    """One camera's stages (median ms) as `camera_period_breakdown` reports them."""
    sim, light, spec = world.sim, world.scene.light, CAMERAS[camera]
    lens = spec.image_lens(sensor=images == "sensor")
    drawn = lens if spec.fisheye_maps is None else spec.fisheye_maps[2]
    at, depth_at = (world.robot.link_pose(link) for link in (spec.image_link, spec.depth_link))
    rgba, _, _ = camera_buffers(sim, at, drawn, light, segmentation=False)
    _, buffer, _ = camera_buffers(sim, depth_at, spec.depth, light, segmentation=False)
    depth = metres(buffer)
    frame = replace(world.capture(camera), image=sensor_image(spec, lens, rgba, None).image)
    noise, rng = DepthNoise(), np.random.default_rng(world.scene.seed)
    stages = {
        "image render": lambda: camera_buffers(sim, at, drawn, light, segmentation=False),
        "image to pixels": lambda: sensor_image(spec, lens, rgba, None),
        "depth render": lambda: camera_buffers(
            sim, depth_at, spec.depth, light, segmentation=False
        ),
        "depth to metres": lambda: metres(buffer),
        "depth noise": lambda: sensor_depth_mm(depth, camera, noise, rng),
        "detection": lambda: detector.detect(frame),
    }
    return {name: _median_ms(work, repeats) for name, work in stages.items()}


def _median_ms(work: Callable[[], object], repeats: int) -> float:
    work()  # the first call at a new size allocates the renderer's buffers
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return round(1000.0 * statistics.median(times), 2)


def sim_speed_table(report: dict) -> str:
    lines = [
        f"# Simulation speed ({report['scene']}, seed {report['seed']})",
        "",
        f"{report['processor']}, {report['cpus']} CPUs (load {report['load_average_1min']} at "
        f"start), commit {report['commit']}, {report['date']}.",
        "Real-time factor = simulated seconds / wall seconds of `spotgrasp scene`'s loop",
        "(setup excluded), recording off. A camera is its image sensor and its depth sensor,",
        "both rendered. Shadows asked for, EGL draws a 4096x4096 shadow map before every image",
        "(as it did always before sim/egl_shadows.py).",
        "",
        "| renderer | images | shadows | cameras | real-time factor | wall s for sim s |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for row in report["runs"]:
        shadows = "on" if row["shadows"] else "off"
        lines.append(
            f"| {row['renderer']} | {row['images']} | {shadows} | {row['cameras']} | "
            f"{row['real_time_factor']:.2f} | {row['wall_s']:.1f} / {row['sim_s']:g} |"
        )
    breakdown = report["breakdown_ms"]
    columns = [(images, camera) for images in breakdown for camera in breakdown[images]]
    stages = list(breakdown[columns[0][0]][columns[0][1]])
    lines += [
        "",
        "Where one camera period's time goes (ms, median of "
        f"{BREAKDOWN_REPEATS}; each camera once, {report['runs'][0]['renderer']} renderer):",
        "",
        "| stage | " + " | ".join(f"{camera} ({images})" for images, camera in columns) + " |",
        "| --- |" + " --- |" * len(columns),
    ]
    for stage in [*stages, "total"]:
        cells = [
            sum(breakdown[i][c].values()) if stage == "total" else breakdown[i][c][stage]
            for i, c in columns
        ]
        lines.append(f"| {stage} | " + " | ".join(f"{v:.1f}" for v in cells) + " |")
    periods = {
        images: sum(sum(stage.values()) for stage in breakdown[images].values())
        for images in breakdown
    }
    lines.append(
        "\nA period of every camera: "
        + ", ".join(f"{images} images {ms:.0f} ms" for images, ms in periods.items())
        + "."
    )
    return "\n".join(lines) + "\n"
