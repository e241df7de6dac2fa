"""The faults benchmark (`spotgrasp bench --faults NAME[,NAME...]`): the chosen strategies on
the dynamic benchmark's scenes with one named fault on purpose per row (docs/faults.md), so a
reader sees what each does to success and time and what the robot did: went on and grasped,
failed with which reason, and, where the link to Spot is lost, how soon the run ended and
whether Spot was told anything after.

A row's fault is the scene key `faults` set on every scene of the row; the sensor, detector,
command, compute and body faults run in-process, the lease and connection faults over
serve-spot (bench/spot_sdk.py `served_trial`). Every timed fault strikes STRIKE_AT after the
run starts: mid-walk for every strategy (the first look ends within about 2 s).
"""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from spotgrasp.bench.dynamic import (
    charged,
    detector_files,
    failed_trial,
    failures_cell,
    finished_trials,
    gather,
    outcome_cells,
    resumed,
    run_shipped_trial,
    shipped_detectors,
    summarise,
    target_distance,
    worker_detectors,
)
from spotgrasp.bench.standard import random_scene
from spotgrasp.config import (
    CameraBlackout,
    ComputeProfile,
    DetectorMiss,
    FaultAt,
    FaultsConfig,
    FramesDropped,
    LatencySpike,
    SceneConfig,
    Stumble,
)
from spotgrasp.executors import DEFAULT_EXECUTOR, ExecutorConfig, ResultLog
from spotgrasp.faults import LINK_FAULTS
from spotgrasp.files import save_figure
from spotgrasp.provenance import machine_line

STRIKE_AT = 3.0  # s after the run starts
BASELINE = "none"  # the row without a fault, for comparison
# Issue 36's faults, each as its scene key sets it.
FAULTS: dict[str, FaultsConfig] = {
    BASELINE: FaultsConfig(),
    "frames_dropped": FaultsConfig(frames_dropped=FramesDropped(camera="wrist", rate=0.2)),
    "frame_blackout": FaultsConfig(
        frame_blackout=CameraBlackout(camera="wrist", at_s=STRIKE_AT, duration_s=1.0)
    ),
    "detector_miss": FaultsConfig(detector_miss=DetectorMiss(at_s=0.0, burst_s=0.5, every_s=1.5)),
    "depth_blackout": FaultsConfig(
        depth_blackout=CameraBlackout(camera="wrist", at_s=STRIKE_AT, duration_s=1.0)
    ),
    "command_lost": FaultsConfig(command_lost=FaultAt(at_s=STRIKE_AT)),
    "latency_spike": FaultsConfig(
        latency_spike=LatencySpike(at_s=STRIKE_AT, duration_s=1.0, factor=5.0)
    ),
    "stumble": FaultsConfig(stumble=Stumble(at_s=STRIKE_AT, push_m=0.1)),
    "lease_taken": FaultsConfig(lease_taken=FaultAt(at_s=STRIKE_AT)),
    "connection_cut": FaultsConfig(connection_cut=FaultAt(at_s=STRIKE_AT)),
}
FAULT_NAMES = tuple(name for name in FAULTS if name != BASELINE)


def fault_scene(fault: str, seed: int, index: int, compute: ComputeProfile) -> SceneConfig:
    """Benchmark scene `index` of `seed`, charged by `compute`, with `fault` on purpose."""
    scene = charged(random_scene(seed, index), compute)
    return scene.model_copy(update={"faults": FAULTS[fault]})


def _run_one(
    detectors: dict[str, dict[str, bytes]], job: tuple[str, int, ComputeProfile, int, str]
) -> dict:
    """One trial in a worker: in-process, or over serve-spot for a link fault."""
    fault, seed, compute, index, strategy = job
    scene = fault_scene(fault, seed, index, compute)
    if fault in LINK_FAULTS:
        from spotgrasp.bench.spot_sdk import served_trial

        detect = worker_detectors(detector_files(detectors))
        trial = {
            "distance_m": target_distance(scene),
            **served_trial(scene, strategy=strategy, detect=detect),
        }
    else:
        trial = run_shipped_trial(scene, strategy, detectors)
    return {"fault": fault, "scene": index, **trial}


def bench_faults(
    *,
    scenes: int,
    faults: Sequence[str],
    strategies: Sequence[str],
    seed: int = 0,
    compute: ComputeProfile = "onboard",
    executor: ExecutorConfig = DEFAULT_EXECUTOR,
    trials_file: Path | None = None,
    progress: Callable[[int, int], None] = lambda done, total: None,
    checkpoint: Callable[[dict], None] = lambda report: None,
) -> dict:
    """Every strategy on scenes 0..scenes-1 of `seed` under each of `faults`; the report.
    Trials go to `trials_file` as they finish; those already there are kept (--resume)."""
    detectors, digests = shipped_detectors()
    jobs = [
        (fault, seed, compute, i, s) for fault in faults for i in range(scenes) for s in strategies
    ]
    with contextlib.ExitStack() as stack:
        log = None
        if trials_file is not None:
            header = {"seed": seed, "compute": compute, "detectors_sha256": digests}
            log = stack.enter_context(ResultLog(trials_file, header))
        trials, todo = resumed(
            jobs,
            log,
            job_key=lambda job: (job[0], job[3], job[4]),  # fault, scene, strategy
            trial_key=lambda t: (t["fault"], t["scene"], t["strategy"]),
        )
        report = functools.partial(
            _report,
            scenes=scenes,
            seed=seed,
            compute=compute,
            faults=faults,
            strategies=strategies,
            executor=executor,
            detectors=digests,
            resumed=len(trials),
        )

        def failed(job: tuple, error: str) -> dict:
            fault, _, _, index, strategy = job
            scene = fault_scene(fault, seed, index, compute)
            return {"fault": fault, "scene": index, **failed_trial(scene, strategy, error)}

        finished = finished_trials(_run_one, todo, detectors, executor, failed, log)
        gather(trials, finished, len(jobs), progress, lambda: checkpoint(report(trials)))
    return {**report(trials), "complete": True}


def _report(
    trials: list[dict],
    *,
    scenes: int,
    seed: int,
    compute: str,
    faults: Sequence[str],
    strategies: Sequence[str],
    executor: ExecutorConfig,
    detectors: dict[str, str],
    resumed: int,
) -> dict:
    trials = sorted(
        trials,
        key=lambda t: (faults.index(t["fault"]), t["scene"], strategies.index(t["strategy"])),
    )
    rows = []
    for fault in faults:
        for strategy in strategies:
            mine = [t for t in trials if t["fault"] == fault and t["strategy"] == strategy]
            rows.append(
                {
                    "fault": fault,
                    "strategy": strategy,
                    "keys": FAULTS[fault].model_dump(exclude_none=True),
                    **summarise(mine),
                    "struck": sum(bool(t.get("faults") or t.get("link_fault")) for t in mine),
                    **_after_link_fault(mine),
                }
            )
    return {
        "benchmark": "faults",
        "scenes": scenes,
        "seed": seed,
        "compute": compute,
        "faults": list(faults),
        "strategies": list(strategies),
        "strike_at_s": STRIKE_AT,
        "executor": executor.kind,
        "workers": executor.workers,
        "address": executor.cluster(),
        "executor_options": executor.describe(),
        "complete": False,
        "detectors_sha256": detectors,
        "resumed": resumed,
        "retried": sum(bool(t.get("retried")) for t in trials),
        "rows": rows,
        "trials": trials,
    }


def _after_link_fault(trials: list[dict]) -> dict:
    """Over the trials a link fault struck: how soon each run ended after it (its session
    closed), the commands Spot received after it, and why Spot stopped."""
    struck = [t["link_fault"] for t in trials if t.get("link_fault")]
    if not struck:
        return {}
    ended = [s["ended_after_s"] for s in struck]
    stops: dict[str, int] = {}
    for s in struck:
        why = s["spot_stopped"] or "not by then"
        stops[why] = stops.get(why, 0) + 1
    return {
        "ended_after_median_s": float(np.median(ended)),
        "ended_after_max_s": max(ended),
        "commands_after": sum(s["commands_after"] for s in struck),
        "spot_stopped": stops,
    }


def faults_table(report: dict) -> str:
    """The Markdown report."""
    done = len(report["trials"])
    lines = [
        "# Faults on purpose\n",
        *([] if report["complete"] else [f"**Partial: {done} trials so far.**\n"]),
        machine_line(report),
        f"`spotgrasp bench --faults {','.join(report['faults'])} --strategies "
        f"{','.join(report['strategies'])} --scenes {report['scenes']} --seed {report['seed']}"
        f"{'' if report['compute'] == 'onboard' else ' --compute ' + report['compute']} "
        f"{report['executor_options']}`: the dynamic benchmark's standard scenes, one fault per "
        f"row (scene key `faults`, docs/faults.md), timed faults striking "
        f"{report['strike_at_s']:g} s after the run starts; lease and connection faults over "
        "serve-spot. Grasp time: simulated, first detection to lift. Struck: trials in which "
        "the fault happened (a command lost needs a command sent after its time; a stumble, "
        "Spot walking).",
        f"{report['retried']} trials retried; {report['resumed']} taken from an earlier run's "
        "trials (--resume).\n",
        "| fault | strategy | success | 95% interval | median grasp time | struck | failures |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in report["rows"]:
        lines.append(
            f"| {row['fault']} | {row['strategy']} | {outcome_cells(row)} | {row['struck']} | "
            f"{failures_cell(row)} |"
        )
    linked = [row for row in report["rows"] if "ended_after_max_s" in row]
    if linked:
        lines += [
            "\n## After the link to Spot was lost\n",
            "Wall time from the fault (serve-spot's clock) to the run's end with its session "
            "closed; commands Spot received after the fault; why Spot stopped.\n",
            "| fault | strategy | run ended after (median, max) | commands after | Spot stopped |",
            "|---|---|---|---|---|",
        ]
        for row in linked:
            stops = ", ".join(f"{k} {v}" for k, v in sorted(row["spot_stopped"].items()))
            lines.append(
                f"| {row['fault']} | {row['strategy']} | {row['ended_after_median_s']:.3f} s, "
                f"{row['ended_after_max_s']:.3f} s | {row['commands_after']} | {stops} |"
            )
    lines.append("\n![plots](faults.png)\n")
    return "\n".join(lines)


def plot_faults(report: dict, path: Path) -> None:
    """Success with its interval per fault, a bar per strategy."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    faults, strategies = report["faults"], report["strategies"]
    figure, axes = plt.subplots(figsize=(max(8.0, 1.2 * len(faults) + 2), 4.5))
    width = 0.8 / len(strategies)
    for i, strategy in enumerate(strategies):
        rows = [r for r in report["rows"] if r["strategy"] == strategy]
        rate = np.array([r["success_rate"] for r in rows])
        interval = np.array([r["success_ci95"] for r in rows])
        spread = np.stack([rate - interval[:, 0], interval[:, 1] - rate])
        x = np.arange(len(rows)) + i * width
        axes.bar(x, rate, width, yerr=spread, capsize=3, label=strategy)
    axes.set_xticks(np.arange(len(faults)) + width * (len(strategies) - 1) / 2, faults)
    axes.tick_params(axis="x", rotation=30)
    axes.set(ylim=(0, 1.1), ylabel="success rate (95% interval)", title="Success under faults")
    axes.legend()
    figure.tight_layout()
    save_figure(figure, path, dpi=100)
    plt.close(figure)
