"""The sensitivity benchmark (`spotgrasp bench sensitivity`): the continuous strategy on the
dynamic benchmark's scenes with one named estimate changed at a time (DESIGN.md §6), so a reader
sees how much its success and grasp time lean on each.

A row is an estimate, a value and the scene keys that set it. The keys go onto each benchmark
scene through `parse_scene`, for every row before any trial runs: a key this tree lacks is an
error that names its row, never a silent run of the default. Rows that make the same scene (each
estimate's modelled value is the benchmark's own scene) share its trials: a trial is of a scene,
known by the digest of its every key.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from spotgrasp.bench.dynamic import (
    CHECKPOINT_EVERY,
    failed_trial,
    failures_cell,
    finished_trials,
    outcome_cells,
    run_shipped_trial,
    shipped_detectors,
    summarise,
)
from spotgrasp.bench.standard import random_scene
from spotgrasp.config import SceneConfig, dump_scene, parse_scene
from spotgrasp.executors import DEFAULT_EXECUTOR, ExecutorConfig, ResultLog
from spotgrasp.files import save_figure
from spotgrasp.provenance import machine_line

STRATEGY = "continuous"  # issue 23 item 5: the strategy whose headline the estimates could move


@dataclass(frozen=True)
class Row:
    """One value of one estimate, and the scene keys that set it (as in a scene file)."""

    estimate: str
    value: str
    keys: Mapping[str, Mapping[str, Any]]

    @property
    def label(self) -> str:
        return f"{self.estimate}={self.value}"


def _rows(estimate: str, key: str, values: Iterable[tuple[str, Mapping[str, Any]]]) -> list[Row]:
    return [Row(estimate, value, {key: setting}) for value, setting in values]


# The values issues 23 and 36 name; each estimate's own section of the scene.
ROWS: tuple[Row, ...] = (
    *_rows(
        "compute",
        "compute",
        [
            ("none", {"profile": "none"}),
            ("onboard", {"profile": "onboard"}),
            ("2x onboard", {"profile": "onboard", "scale": 2.0}),
        ],
    ),
    *_rows("sway", "noise", [(f"{k:g}x", {"sway": k}) for k in (0.0, 1.0, 2.0)]),
    *_rows(
        "tracking_error", "noise", [(f"{k:g}x", {"tracking_scale": k}) for k in (0.0, 1.0, 1.5)]
    ),
    *_rows(
        "odometry_drift",
        "noise",
        [(f"{k:.0%}", {"odometry_drift": k}) for k in (0.0, 0.01, 0.02)],
    ),
    *_rows("pad_friction", "physics", [(f"{k:.1f}", {"pad_friction": k}) for k in (0.8, 1.0, 1.5)]),
    *_rows("bear_mass", "physics", [(f"{k:g} kg", {"bear_mass": k}) for k in (0.15, 0.25, 0.4)]),
    *_rows("bear_model", "physics", [(m, {"bear_model": m}) for m in ("plush", "uniform")]),
)
ESTIMATES: tuple[str, ...] = tuple(dict.fromkeys(row.estimate for row in ROWS))


def rows_of(estimates: Sequence[str] = ESTIMATES) -> list[Row]:
    """The rows of the named estimates, in the benchmark's order."""
    return [row for row in ROWS if row.estimate in estimates]


def row_scene(row: Row, seed: int, index: int) -> SceneConfig:
    """Benchmark scene `index` of `seed` with the row's keys on it; a key or value the scene
    model refuses is a ConfigError naming the row."""
    data = _merged(dump_scene(random_scene(seed, index)), row.keys)
    return parse_scene(data, f"sensitivity row {row.label}")


def check_rows(estimates: Sequence[str], seed: int) -> None:
    """Raise ConfigError for the first row whose keys the scene model refuses (every scene of
    a row gets the same keys: its first scene tells)."""
    for row in rows_of(estimates):
        row_scene(row, seed, 0)


def _merged(data: Mapping[str, Any], keys: Mapping[str, Any]) -> dict[str, Any]:
    """`data` with `keys` written over it, section by section."""
    merged = dict(data)
    for key, value in keys.items():
        inner = merged.get(key)
        both_sections = isinstance(value, Mapping) and isinstance(inner, Mapping)
        merged[key] = _merged(inner, value) if both_sections else value
    return merged


def scene_digest(scene: SceneConfig) -> str:
    """What a trial is of: the scene, every key of it."""
    text = json.dumps(dump_scene(scene), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _run_one(detectors: dict[str, dict[str, bytes]], job: tuple[int, str, dict]) -> dict:
    """One trial in a worker: the continuous strategy on one (row's) scene."""
    index, digest, data = job
    scene = parse_scene(data)
    return {"scene": index, "scene_sha256": digest, **run_shipped_trial(scene, STRATEGY, detectors)}


def bench_sensitivity(
    *,
    scenes: int,
    estimates: Sequence[str] = ESTIMATES,
    seed: int = 0,
    executor: ExecutorConfig = DEFAULT_EXECUTOR,
    trials_file: Path | None = None,
    progress: Callable[[int, int], None] = lambda done, total: None,
    checkpoint: Callable[[dict], None] = lambda report: None,
) -> dict:
    """Continuous on scenes 0..scenes-1 of `seed` for every row of `estimates`; the report.

    Trials go to `trials_file` as they finish, and those already there (a cut-off run of the
    same seed and detectors) are kept and not run again; `checkpoint` receives the report so
    far every CHECKPOINT_EVERY trials.
    """
    rows = rows_of(estimates)
    row_trials: dict[str, list[tuple[int, str]]] = {}  # a row's trials, by (scene, digest)
    jobs: dict[tuple[int, str], tuple[int, str, dict]] = {}
    for row in rows:
        row_trials[row.label] = []
        for index in range(scenes):
            scene = row_scene(row, seed, index)
            key = (index, scene_digest(scene))
            row_trials[row.label].append(key)
            jobs.setdefault(key, (*key, dump_scene(scene)))
    detectors, digests = shipped_detectors()
    modelled = {(i, scene_digest(random_scene(seed, i))) for i in range(scenes)}
    with contextlib.ExitStack() as stack:
        log = None
        if trials_file is not None:
            header = {"seed": seed, "strategy": STRATEGY, "detectors_sha256": digests}
            log = stack.enter_context(ResultLog(trials_file, header))
        earlier = {(t["scene"], t["scene_sha256"]): t for t in log.earlier} if log else {}
        trials = {key: t for key, t in earlier.items() if key in jobs}
        report = functools.partial(
            _report,
            rows=rows,
            row_trials=row_trials,
            modelled=modelled,
            scenes=scenes,
            seed=seed,
            executor=executor,
            detectors=digests,
            resumed=len(trials),
        )
        todo = [job for key, job in jobs.items() if key not in trials]

        def failed(job: tuple[int, str, dict], error: str) -> dict:
            index, digest, data = job
            scene = parse_scene(data)
            return {"scene": index, "scene_sha256": digest, **failed_trial(scene, STRATEGY, error)}

        progress(len(trials), len(jobs))
        for job, trial in finished_trials(_run_one, todo, detectors, executor, failed, log):
            trials[job[:2]] = trial
            progress(len(trials), len(jobs))
            if len(trials) % CHECKPOINT_EVERY == 0 and len(trials) < len(jobs):
                checkpoint(report(trials))
    return {**report(trials), "complete": True}


def _report(
    trials: dict[tuple[int, str], dict],
    *,
    rows: Sequence[Row],
    row_trials: dict[str, list[tuple[int, str]]],
    modelled: set[tuple[int, str]],
    scenes: int,
    seed: int,
    executor: ExecutorConfig,
    detectors: dict[str, str],
    resumed: int,
) -> dict:
    summaries = []
    for row in rows:
        keys = row_trials[row.label]
        summaries.append(
            {
                "estimate": row.estimate,
                "value": row.value,
                "keys": row.keys,
                "as_modelled": set(keys) <= modelled,  # the benchmark's own scenes
                **summarise([trials[key] for key in keys if key in trials]),
            }
        )
    return {
        "benchmark": "sensitivity",
        "scenes": scenes,
        "seed": seed,
        "strategy": STRATEGY,
        "estimates": list(dict.fromkeys(row.estimate for row in rows)),
        "executor": executor.kind,
        "workers": executor.workers,
        "address": executor.cluster(),
        "executor_options": executor.describe(),
        "complete": False,
        "detectors_sha256": detectors,
        "resumed": resumed,
        "retried": sum(bool(t.get("retried")) for t in trials.values()),
        "rows": summaries,
        "trials": sorted(trials.values(), key=lambda t: (t["scene"], t["scene_sha256"])),
    }


def sensitivity_table(report: dict) -> str:
    """The Markdown report."""
    some = (
        ""
        if report["estimates"] == list(ESTIMATES)
        else "".join(f" --only {e}" for e in report["estimates"])
    )
    done = len(report["trials"])
    lines = [
        "# Sensitivity of the continuous strategy to the estimates\n",
        *([] if report["complete"] else [f"**Partial: {done} trials so far.**\n"]),
        machine_line(report),
        f"`spotgrasp bench sensitivity --scenes {report['scenes']} --seed {report['seed']} "
        f"{report['executor_options']}{some}`: the continuous strategy on the dynamic "
        "benchmark's scenes of that seed, one estimate changed at a time. Grasp time: "
        "simulated, first detection to lift. * = the benchmark's own scenes (the modelled "
        "value; such rows share their trials).",
        f"{report['retried']} trials retried; {report['resumed']} taken from an earlier run's "
        "trials (--resume).\n",
        "| estimate | value | success | 95% interval | median grasp time | failures |",
        "|---|---|---|---|---|---|",
    ]
    for row in report["rows"]:
        lines.append(
            f"| {row['estimate']} | {row['value']}{' *' if row['as_modelled'] else ''} | "
            f"{outcome_cells(row)} | {failures_cell(row)} |"
        )
    lines.append("\n![plots](sensitivity.png)\n")
    return "\n".join(lines)


def plot_sensitivity(report: dict, path: Path) -> None:
    """Success with its interval and median grasp time per row, grouped by estimate."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    rows = report["rows"]
    groups = list(dict.fromkeys(row["estimate"] for row in rows))
    # the rows in order, one slot of space between estimates
    slots = [i + groups.index(row["estimate"]) for i, row in enumerate(rows)]
    figure, (rates, times) = plt.subplots(2, 1, figsize=(max(8.0, 0.8 * len(rows) + 2), 7.5))
    for colour, group in enumerate(groups):
        members = [i for i, row in enumerate(rows) if row["estimate"] == group]
        x = [slots[i] for i in members]
        rate = np.array([rows[i]["success_rate"] for i in members])
        interval = np.array([rows[i]["success_ci95"] for i in members])
        spread = np.stack([rate - interval[:, 0], interval[:, 1] - rate])
        rates.bar(x, rate, yerr=spread, capsize=4, color=f"C{colour}", label=group)
        medians = [rows[i]["grasp_time_median_s"] for i in members]
        times.bar(x, [np.nan if m is None else m for m in medians], color=f"C{colour}")
    for axes in (rates, times):
        axes.set_xticks(slots, [row["value"] for row in rows], fontsize=8)
    rates.set(ylim=(0, 1.15), ylabel="success rate (95% interval)", title="Success")
    rates.legend(fontsize=8, ncols=len(groups), loc="upper center")
    times.set(ylabel="median grasp time (s, simulated)", title="Median grasp time of successes")
    figure.tight_layout()
    save_figure(figure, path, dpi=100)
    plt.close(figure)
