"""The dynamic-grasp benchmark (`spotgrasp bench`): every chosen strategy on the same random
scenes, on local worker processes or a Ray cluster (executors.py); success with a 95% interval,
grasp time, speed-up against sequential on the scenes both solved, and the failure reasons.

Scenes are drawn from a family and a seed: the standard family (standard.py, the sealed tables'
scenes) or the wide family (wide.py), which draws wider; the report breaks the results down by
category of scene (categories.py). Perception is the shipped detectors; nothing reads the truth
but the world's judge.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import math
import statistics
import tempfile
from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from spotgrasp.bench.budget import lower_bound
from spotgrasp.bench.categories import category_breakdown, category_table, scene_categories
from spotgrasp.bench.moving import DESCRIPTION as MOVING_DESCRIPTION
from spotgrasp.bench.moving import moving_scene
from spotgrasp.bench.standard import DESCRIPTION as STANDARD_DESCRIPTION
from spotgrasp.bench.standard import random_scene
from spotgrasp.bench.wide import DESCRIPTION as WIDE_DESCRIPTION
from spotgrasp.bench.wide import wide_scene
from spotgrasp.config import ComputeProfile, SceneConfig
from spotgrasp.executors import DEFAULT_EXECUTOR, ExecutorConfig, ResultLog, run_jobs
from spotgrasp.files import save_figure
from spotgrasp.provenance import machine_line
from spotgrasp.stats import wilson_interval

if TYPE_CHECKING:  # the CLI imports this module before the heavy libraries
    from spotgrasp.perception.types import DetectFn
    from spotgrasp.record import Recorder

CHECKPOINT_EVERY = 30  # trials between partial reports


FAMILIES: dict[str, Callable[[int, int], SceneConfig]] = {
    "standard": random_scene,
    "wide": wide_scene,
    "moving": moving_scene,
}
DESCRIPTIONS = {
    "standard": STANDARD_DESCRIPTION,
    "wide": WIDE_DESCRIPTION,
    "moving": MOVING_DESCRIPTION,
}


def family_scene(family: str, seed: int, index: int) -> SceneConfig:
    """Scene `index` of `family`'s set drawn from `seed`."""
    return FAMILIES[family](seed, index)


def charged(scene: SceneConfig, compute: ComputeProfile) -> SceneConfig:
    """`scene` with its computers' costs charged by `compute` (tasks/compute.py)."""
    return scene.model_copy(
        update={"compute": scene.compute.model_copy(update={"profile": compute})}
    )


def _run_one(
    detectors: dict[str, dict[str, bytes]], job: tuple[str, int, ComputeProfile, int, str]
) -> dict:
    """One trial of the benchmark in a worker."""
    family, seed, compute, index, strategy = job
    scene = charged(family_scene(family, seed, index), compute)
    return {"scene": index, **run_shipped_trial(scene, strategy, detectors)}


def run_trial(
    scene: SceneConfig, strategy: str, detect: DetectFn, *, recorder: Recorder | None = None
) -> dict:
    """One trial's record (less its scene number); `bench scene INDEX --record` replays one
    with a recorder (recording changes nothing in the run)."""
    from spotgrasp.inprocess.runs import run_dynamic_grasp
    from spotgrasp.record import Recorder

    result = run_dynamic_grasp(
        scene,
        strategy=strategy,
        detect=detect,
        recorder=Recorder.disabled() if recorder is None else recorder,
    )
    return {"distance_m": target_distance(scene), **result.to_json()}


def run_shipped_trial(
    scene: SceneConfig, strategy: str, detectors: dict[str, dict[str, bytes]]
) -> dict:
    """`run_trial` with the run's own detectors (sent as their files' contents: a Ray node has
    no copy of the driver's)."""
    return run_trial(scene, strategy, worker_detectors(detector_files(detectors)))


def detector_files(detectors: dict[str, dict[str, bytes]]) -> tuple[tuple[str, str, bytes], ...]:
    """The run's detectors as (name, suffix, contents): what `worker_detectors` loads."""
    return tuple(
        (name, suffix, data) for name, parts in detectors.items() for suffix, data in parts.items()
    )


@functools.cache
def worker_detectors(files: tuple[tuple[str, str, bytes], ...]) -> DetectFn:
    """The detectors of `files` (name, suffix, contents), loaded once in each worker process
    and kept for its later trials: loading both takes about a second, a tenth of a trial."""
    from spotgrasp.tasks.perceive import TrainedDetectors

    with tempfile.TemporaryDirectory() as folder:
        for name, suffix, data in files:
            (Path(folder) / f"{name}{suffix}").write_bytes(data)
        detectors = TrainedDetectors(
            weights={name: Path(folder) / f"{name}.pt" for name, _, _ in files}
        )
        detectors.load()
    return detectors


def target_distance(scene: SceneConfig) -> float:
    """How far the target stands from the odom origin (m): a trial record's `distance_m`."""
    target = scene.target_object
    return round(math.hypot(target.x, target.y), 3)


def finished_trials(
    run_one: Callable[[Any, Any], dict],
    jobs: Sequence[Any],
    detectors: dict[str, dict[str, bytes]],
    executor: ExecutorConfig,
    failed: Callable[[Any, str], dict],
    log: ResultLog | None,
) -> Iterator[tuple[Any, dict]]:
    """Each job with its trial's record as it finishes (`failed(job, error)`'s where it raised
    or lost its worker on every attempt), marked whether it was retried (and why, in
    `retried_after`) and appended to `log`: what every trial-based benchmark does with its
    jobs."""
    for result in run_jobs(run_one, jobs, shared=detectors, config=executor):
        trial = result.value if result.error is None else failed(result.job, result.error)
        trial = {**trial, "retried": result.attempts > 1}
        if result.earlier_errors:
            trial["retried_after"] = list(result.earlier_errors)
        if log is not None:
            log.append(trial)
        yield result.job, trial


def resumed(
    jobs: Sequence[Any],
    log: ResultLog | None,
    *,
    job_key: Callable[[Any], tuple],
    trial_key: Callable[[dict], tuple],
) -> tuple[list[dict], list[Any]]:
    """The trials `log` holds of `jobs` from an earlier run that was cut off, and the jobs
    still to run; a job and its trial share a key."""
    earlier = {trial_key(t): t for t in log.earlier} if log else {}
    wanted = {job_key(job) for job in jobs}
    trials = [t for key, t in earlier.items() if key in wanted]
    return trials, [job for job in jobs if job_key(job) not in earlier]


def outcome_cells(summary: dict) -> str:
    """A summary's success, its 95% interval and median grasp time as Markdown table cells."""
    low, high = summary["success_ci95"]
    median = summary["grasp_time_median_s"]
    return (
        f"{summary['successes']}/{summary['trials']} ({summary['success_rate']:.1%}) | "
        f"{low:.1%}-{high:.1%} | {'-' if median is None else f'{median:.2f} s'}"
    )


def failures_cell(summary: dict) -> str:
    """A summary's failure reasons and counts, as one table cell."""
    return ", ".join(f"{k} {v}" for k, v in sorted(summary["failures"].items())) or "-"


def failed_trial(scene: SceneConfig, strategy: str, reason: str) -> dict:
    """The record (less its scene number) of a trial that raised or lost its worker on every
    attempt."""
    return {
        "distance_m": target_distance(scene),
        "success": False,
        "strategy": strategy,
        "grasp_time_s": None,
        "failure": reason,
        "base_error_m": None,
        "judge": None,  # the world went with the worker
    }


def shipped_detectors() -> tuple[dict[str, dict[str, bytes]], dict[str, str]]:
    """The shipped detectors' files, read once, first (weights replaced on disk during a run
    cannot mix into it), and their digests for the report."""
    detectors = {name: _read_weights(name) for name in ("wrist", "spot")}
    return detectors, {name: _sha256(files[".pt"]) for name, files in detectors.items()}


def bench_dynamic(
    *,
    scenes: int,
    strategies: Sequence[str],
    seed: int = 0,
    family: str = "standard",
    compute: ComputeProfile = "onboard",
    executor: ExecutorConfig = DEFAULT_EXECUTOR,
    trials_file: Path | None = None,
    progress: Callable[[int, int], None] = lambda done, total: None,
    checkpoint: Callable[[dict], None] = lambda report: None,
) -> dict:
    """Run every strategy on scenes 0..scenes-1 of `family` and `seed`, compute charged by the
    `compute` profile; the report (JSON-able).

    Each trial is appended to `trials_file` as it finishes; the trials already there (from a
    run of the same family, seed and detectors that was cut off) are kept and not run again.
    `checkpoint` receives the report so far every CHECKPOINT_EVERY trials (`complete` false).
    """
    detectors, digests = shipped_detectors()
    jobs = [(family, seed, compute, i, s) for i in range(scenes) for s in strategies]
    with contextlib.ExitStack() as stack:
        log = None
        if trials_file is not None:
            header = {
                "family": family,
                "seed": seed,
                "compute": compute,
                "detectors_sha256": digests,
            }
            log = stack.enter_context(ResultLog(trials_file, header))
        trials, todo = resumed(
            jobs, log, job_key=lambda job: job[-2:], trial_key=lambda t: (t["scene"], t["strategy"])
        )
        report = functools.partial(
            _report,
            scenes=scenes,
            seed=seed,
            family=family,
            compute=compute,
            strategies=strategies,
            executor=executor,
            detectors=digests,
            resumed=len(trials),
        )

        def failed(job: tuple, error: str) -> dict:
            index, strategy = job[-2:]
            scene = family_scene(family, seed, index)
            return {"scene": index, **failed_trial(scene, strategy, error)}

        finished = finished_trials(_run_one, todo, detectors, executor, failed, log)
        gather(trials, finished, len(jobs), progress, lambda: checkpoint(report(trials)))
    return {**report(trials), "complete": True}


def gather(
    trials: list[dict],
    finished: Iterator[tuple[Any, dict]],
    total: int,
    progress: Callable[[int, int], None],
    checkpoint: Callable[[], None],
) -> None:
    """Append each finished trial to `trials`, telling `progress` and, every CHECKPOINT_EVERY
    trials short of `total`, `checkpoint`."""
    progress(len(trials), total)
    for _, trial in finished:
        trials.append(trial)
        progress(len(trials), total)
        if len(trials) % CHECKPOINT_EVERY == 0 and len(trials) < total:
            checkpoint()


def _report(
    trials,
    *,
    scenes,
    seed,
    strategies,
    executor,
    detectors,
    family="standard",
    compute="onboard",
    resumed=0,
) -> dict:
    trials = sorted(trials, key=lambda t: (t["scene"], strategies.index(t["strategy"])))
    summary = {s: summarise([t for t in trials if t["strategy"] == s]) for s in strategies}
    if "sequential" in strategies:
        for strategy in strategies:
            summary[strategy]["vs_sequential"] = _speedup(trials, strategy)
    drawn = {i: family_scene(family, seed, i) for i in sorted({t["scene"] for t in trials})}
    bounds = {i: lower_bound(scene).total_s for i, scene in drawn.items()}
    for strategy in strategies:
        summary[strategy]["vs_lower_bound"] = _vs_bound(trials, strategy, bounds)
    return {
        "scenes": scenes,
        "seed": seed,
        "family": family,
        "compute": compute,
        "strategies": list(strategies),
        "executor": executor.kind,
        "workers": executor.workers,
        "address": executor.cluster(),
        "executor_options": executor.describe(),
        "complete": False,
        "detectors_sha256": detectors,
        "resumed": resumed,
        "retried": sum(bool(t.get("retried")) for t in trials),
        "summary": summary,
        "categories": category_breakdown(trials, drawn, strategies),
        "scene_categories": {i: scene_categories(scene) for i, scene in drawn.items()},
        "lower_bounds_s": {i: round(bound, 3) for i, bound in bounds.items()},
        "trials": trials,
    }


def _vs_bound(trials: list[dict], strategy: str, bounds: dict[int, float]) -> dict:
    """A strategy's successful grasp times as multiples of their scenes' lower bounds
    (budget.py): median and quartiles."""
    ratios = [
        t["grasp_time_s"] / bounds[t["scene"]]
        for t in trials
        if t["strategy"] == strategy and t["success"] and bounds[t["scene"]] > 0.0
    ]
    if not ratios:
        return {"successes": 0}
    p25, median, p75 = np.percentile(ratios, [25, 50, 75])
    return {
        "successes": len(ratios),
        "median": round(float(median), 3),
        "p25": round(float(p25), 3),
        "p75": round(float(p75), 3),
    }


def _read_weights(name: str) -> dict[str, bytes]:
    from spotgrasp.perception.detection.detector import resolve_weights

    source = resolve_weights(name)
    return {suffix: source.with_suffix(suffix).read_bytes() for suffix in (".pt", ".json")}


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:16]


def summarise(trials: list[dict]) -> dict:
    """Success with its 95% interval, grasp times of the successes, failure reasons."""
    wins = [t for t in trials if t["success"]]
    times = sorted(t["grasp_time_s"] for t in wins)
    low, high = wilson_interval(len(wins), len(trials))
    errors = [t["base_error_m"] for t in trials if t["base_error_m"] is not None]
    # Spot's true speed when the fingers closed (records before the judge kept it lack it)
    closing = [
        t["base_speed_at_close_mps"] for t in wins if t.get("base_speed_at_close_mps") is not None
    ]
    return {
        "trials": len(trials),
        "successes": len(wins),
        "success_rate": len(wins) / len(trials) if trials else 0.0,
        "success_ci95": [round(low, 4), round(high, 4)],
        "grasp_time_median_s": statistics.median(times) if times else None,
        "grasp_time_p25_s": float(np.percentile(times, 25)) if times else None,
        "grasp_time_p75_s": float(np.percentile(times, 75)) if times else None,
        "base_error_median_m": statistics.median(errors) if errors else None,
        "base_speed_at_close_median_mps": statistics.median(closing) if closing else None,
        "failures": dict(Counter(t["failure"] for t in trials if not t["success"])),
    }


def _speedup(trials: list[dict], strategy: str) -> dict:
    """Against sequential on the scenes both solved: how much shorter the grasp was."""
    by_scene = {(t["scene"], t["strategy"]): t for t in trials}
    pairs = [
        (by_scene[(i, strategy)]["grasp_time_s"], by_scene[(i, "sequential")]["grasp_time_s"])
        for i in {t["scene"] for t in trials}
        if by_scene.get((i, strategy), {}).get("success")
        and by_scene.get((i, "sequential"), {}).get("success")
    ]
    if not pairs:
        return {"scenes_both_solved": 0}
    mine = statistics.median(p[0] for p in pairs)
    theirs = statistics.median(p[1] for p in pairs)
    return {
        "scenes_both_solved": len(pairs),
        "median_s": round(mine, 3),
        "sequential_median_s": round(theirs, 3),
        "shorter_by": round(1.0 - mine / theirs, 4),
        "per_scene_shorter_by_median": round(statistics.median(1.0 - a / b for a, b in pairs), 4),
    }


def dynamic_table(report: dict) -> str:
    """The Markdown report."""
    from spotgrasp.strategies import STRATEGIES

    done = len(report["trials"]) // max(len(report["strategies"]), 1)
    chosen = report["strategies"]
    some = "" if tuple(chosen) == STRATEGIES else f" --strategies {','.join(chosen)}"
    family = report["family"]
    option = "" if family == "standard" else f" --family {family}"
    compute = report.get("compute", "onboard")  # reports before the option charged onboard
    option += "" if compute == "onboard" else f" --compute {compute}"
    lines = [
        "# Dynamic grasp benchmark\n",
        *([] if report["complete"] else [f"**Partial: {done} of {report['scenes']} scenes.**\n"]),
        machine_line(report),
        f"`spotgrasp bench{option} --scenes {report['scenes']} --seed {report['seed']} "
        f"{report['executor_options']}{some}`: {report['scenes']} random scenes of the {family} "
        f"family ({DESCRIPTIONS[family]}), Spot's seed tracking error, realistic depth, the "
        f"shipped detectors, compute charged `{compute}`. Grasp time: simulated, first "
        "detection to lift; vs lower bound: as a multiple of the least time any strategy could "
        "take on its scene (bench/budget.py: the walk into the arm's reach at Spot's limits, "
        "the close, the judge's lift), over the successes.",
        f"{report['retried']} trials retried (raised or lost their worker, then ran again); "
        f"{report['resumed']} taken from an earlier run's trials (--resume).\n",
        "| strategy | success | 95% interval | grasp time median (p25-p75) | vs sequential "
        "(scenes both solved) | vs lower bound, median (p25-p75) | Spot's speed at closing, "
        "median | median base error | failures |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for strategy in report["strategies"]:
        s = report["summary"][strategy]
        low, high = s["success_ci95"]
        time = (
            f"{s['grasp_time_median_s']:.2f} s ({s['grasp_time_p25_s']:.2f}-"
            f"{s['grasp_time_p75_s']:.2f})"
            if s["grasp_time_median_s"] is not None
            else "-"
        )
        versus = s.get("vs_sequential", {})
        speed = (
            f"{versus['shorter_by']:.0%} shorter ({versus['scenes_both_solved']})"
            if versus.get("scenes_both_solved")
            else "-"
        )
        bound = s.get("vs_lower_bound", {})  # reports before the budget had none
        ratio = (
            f"{bound['median']:.2f}x ({bound['p25']:.2f}-{bound['p75']:.2f})"
            if bound.get("successes")
            else "-"
        )
        error = s["base_error_median_m"]
        closing = s.get("base_speed_at_close_median_mps")
        lines.append(
            f"| {strategy} | {s['successes']}/{s['trials']} ({s['success_rate']:.1%}) | "
            f"{low:.1%}-{high:.1%} | {time} | {speed} | {ratio} | "
            f"{'-' if closing is None else f'{closing:.2f} m/s'} | "
            f"{'-' if error is None else f'{100 * error:.0f} cm'} | {failures_cell(s)} |"
        )
    lines.append("\n## By category of scene\n")
    lines.append(
        "Each cell: successes/trials, median grasp time of the successes. A scene's category "
        "is read off its scene file as drawn (bench/categories.py).\n"
    )
    lines.append(category_table(report["categories"], chosen))
    lines.append("\n![plots](dynamic_grasp.png)\n")
    return "\n".join(lines)


def plot_dynamic(report: dict, path: Path) -> None:
    """Success with its interval, grasp-time spread and failure reasons per strategy."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    names = report["strategies"]
    summary = report["summary"]
    figure, (rates, times, budget, failures) = plt.subplots(1, 4, figsize=(19, 4.5))
    rate = [summary[n]["success_rate"] for n in names]
    errors = np.array(
        [
            [r - summary[n]["success_ci95"][0], summary[n]["success_ci95"][1] - r]
            for n, r in zip(names, rate, strict=True)
        ]
    ).T
    rates.bar(names, rate, yerr=errors, capsize=6, color="tab:blue")
    rates.set(ylim=(0, 1.05), ylabel="success rate (95% interval)", title="Success")
    spread = [
        [t["grasp_time_s"] for t in report["trials"] if t["strategy"] == n and t["success"]]
        for n in names
    ]
    times.boxplot([s or [np.nan] for s in spread], tick_labels=names)
    times.set(ylabel="grasp time (s, simulated)", title="Grasp time of successes")
    bounds = {int(i): b for i, b in report.get("lower_bounds_s", {}).items()}
    ratios = [
        [
            t["grasp_time_s"] / bounds[t["scene"]]
            for t in report["trials"]
            if t["strategy"] == n and t["success"] and bounds.get(t["scene"])
        ]
        for n in names
    ]
    budget.boxplot([r or [np.nan] for r in ratios], tick_labels=names)
    budget.set(ylabel="grasp time / lower bound", title="Against the lower bound (budget.py)")
    reasons = sorted({r for n in names for r in summary[n]["failures"]})
    width = 0.8 / max(len(names), 1)
    for i, n in enumerate(names):
        counts = [summary[n]["failures"].get(r, 0) for r in reasons]
        failures.bar(np.arange(len(reasons)) + i * width, counts, width, label=n)
    failures.set_xticks(np.arange(len(reasons)) + width * (len(names) - 1) / 2, reasons)
    failures.tick_params(axis="x", rotation=30)
    failures.set(ylabel="trials", title="Failure reasons")
    failures.legend()
    figure.tight_layout()
    save_figure(figure, path, dpi=100)
    plt.close(figure)
