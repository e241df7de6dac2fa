"""Benchmarks: numbers that move with the machine go here, never into tests.

Each benchmark writes `<name>.json` (every number, with the machine, commit and seeds) and
`<name>.md` (a short table) under the output folder, so runs can be compared run against run.
"""

from __future__ import annotations

from collections.abc import Callable

from spotgrasp.config import SceneConfig
from spotgrasp.provenance import machine_info
from spotgrasp.record import Recorder
from spotgrasp.tasks.scene_tour import run_scene_tour

RENDERERS = ("egl", "tiny")
# Camera rates (Hz) per run: physics and control only, the wrist camera alone as while walking up,
# then every camera at 5 Hz and at 15 Hz.
CAMERA_SETS = {
    "off": {"wrist": 0.0, "spot_left": 0.0, "spot_right": 0.0},
    "wrist 5 Hz": {"wrist": 5.0, "spot_left": 0.0, "spot_right": 0.0},
    "all 5 Hz": {"wrist": 5.0, "spot_left": 5.0, "spot_right": 5.0},
    "all 15 Hz": {"wrist": 15.0, "spot_left": 15.0, "spot_right": 15.0},
}


def bench_sim_speed(
    scene: SceneConfig, *, duration: float, progress: Callable[[str], None] = lambda _: None
) -> dict:
    """Real-time factor of `spotgrasp scene` (recording off) per renderer and camera rate."""
    rows = []
    for renderer in RENDERERS:
        for label, rates in CAMERA_SETS.items():
            progress(f"{renderer} renderer, cameras {label}")
            configured = scene.model_copy(
                update={
                    "sim": scene.sim.model_copy(update={"renderer": renderer}),
                    "cameras": scene.cameras.model_copy(update=rates),
                }
            )
            result = run_scene_tour(configured, duration=duration, recorder=Recorder.disabled())
            if (
                result.renderer != renderer
            ):  # EGL asked for but not available: skip, do not mislabel
                continue
            rows.append(
                {
                    "renderer": renderer,
                    "cameras": label,
                    "frames": result.frames,
                    "sim_s": duration,
                    "wall_s": round(result.wall_time_s, 3),
                    "real_time_factor": round(result.real_time_factor, 3),
                }
            )
    return {
        "benchmark": "sim_speed",
        "scene": scene.name,
        "seed": scene.seed,
        **machine_info(),
        "runs": rows,
    }


def sim_speed_table(report: dict) -> str:
    lines = [
        f"# Simulation speed ({report['scene']}, seed {report['seed']})",
        "",
        f"{report['processor']}, {report['cpus']} CPUs (load {report['load_average_1min']} at "
        f"start), commit {report['commit']}, {report['date']}.",
        "Real-time factor = simulated seconds / wall seconds of `spotgrasp scene`'s loop",
        "(setup excluded), recording off. A camera is its image sensor and its depth sensor,",
        "both rendered.",
        "",
        "| renderer | cameras | real-time factor | wall s for sim s |",
        "| --- | --- | --- | --- |",
    ]
    for row in report["runs"]:
        lines.append(
            f"| {row['renderer']} | {row['cameras']} | {row['real_time_factor']:.2f} "
            f"| {row['wall_s']:.1f} / {row['sim_s']:g} |"
        )
    return "\n".join(lines) + "\n"
