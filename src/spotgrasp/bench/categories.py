"""The dynamic-grasp benchmark's results by category of scene: range, bearing, clutter near the
bear, an obstacle on the way, floor, light, the bear's scale (issue 24) and its speed (issue 35).

A scene's categories are read off its scene config, as drawn: a label of the scene, never
anything measured during the run.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Mapping, Sequence

import numpy as np

from spotgrasp.config import FloorConfig, LightConfig, SceneConfig
from spotgrasp.perception.datasets.synth_looks import UNSEEN_FLOORS, UNSEEN_LIGHTS

RANGE_BINS = (2.5, 3.5, 5.0)  # m: the standard family's 2.5-5 m split at 3.5, and both ends
BEARING_BINS = (7.0, 14.0)  # deg either side of ahead: thirds of the wide family's 21 deg
SCALE_BINS = (0.9, 1.1)  # x the bear's nominal size
SPEED_BINS = (0.05, 0.15, 0.3)  # m/s the bear is carried at (the moving family: 0.05-0.4)
NEAR_BEAR = 0.5  # m: clutter near the bear (the standard family keeps every object this apart)
# on the way: within Spot's half-width (0.25 m) and its avoidance's 0.1 m padding
# (sim/avoidance.py) of the straight line from Spot's centre to NEAR_BEAR before the bear
WAY_HALF_WIDTH = 0.35


def _bins(edges: Sequence[float], unit: str) -> list[str]:
    """Every bin's label, in order: '< a', 'a-b', ..., '>= z'."""
    middle = [f"{low:g}-{high:g}{unit}" for low, high in zip(edges, edges[1:], strict=False)]
    return [f"< {edges[0]:g}{unit}", *middle, f">= {edges[-1]:g}{unit}"]


# each category's labels, in the order the report lists them
LABELS: dict[str, list[str]] = {
    "range": _bins(RANGE_BINS, " m"),
    "bearing": _bins(BEARING_BINS, " deg"),
    "clutter near the bear": ["no", "yes"],
    "on the way": ["no", "yes"],
    "floor": ["default", *UNSEEN_FLOORS, "other"],
    "light": ["default", *UNSEEN_LIGHTS, "other"],
    "scale": _bins(SCALE_BINS, ""),
    "bear's speed": _bins(SPEED_BINS, " m/s"),
}
CATEGORIES = tuple(LABELS)


def scene_categories(scene: SceneConfig) -> dict[str, str]:
    """The scene's label in each of CATEGORIES."""
    base = scene.robot.base
    target = scene.target_object
    bear = np.array([target.x - base.x, target.y - base.y])
    distance = float(np.linalg.norm(bear))
    bearing = math.degrees(abs(_wrap(math.atan2(bear[1], bear[0]) - base.yaw)))
    others = [np.array([o.x - base.x, o.y - base.y]) for o in scene.objects if o is not target]
    nearest = min((float(np.linalg.norm(o - bear)) for o in others), default=math.inf)
    speed = 0.0 if target.motion is None else math.hypot(*target.motion.velocity)
    return {
        "range": _bin(distance, RANGE_BINS, " m"),
        "bearing": _bin(bearing, BEARING_BINS, " deg"),
        "clutter near the bear": "yes" if nearest < NEAR_BEAR else "no",
        "on the way": "yes" if any(_on_the_way(o, bear) for o in others) else "no",
        "floor": _member(scene.floor, FloorConfig, UNSEEN_FLOORS),
        "light": _member(scene.light, LightConfig, UNSEEN_LIGHTS),
        "scale": _bin(target.scale, SCALE_BINS, ""),
        "bear's speed": _bin(speed, SPEED_BINS, " m/s"),
    }


def category_breakdown(
    trials: Sequence[dict], scenes: Mapping[int, SceneConfig], strategies: Sequence[str]
) -> dict[str, dict[str, dict]]:
    """For each category and label: its scenes, and each strategy's successes, trials and
    median grasp time of the successes (JSON-able; labels in order)."""
    labels = {index: scene_categories(scene) for index, scene in scenes.items()}
    breakdown: dict[str, dict[str, dict]] = {}
    for category in CATEGORIES:
        rows: dict[str, dict] = {}
        present = {labels[i][category] for i in labels}
        for label in (label for label in LABELS[category] if label in present):
            chosen = {i for i in labels if labels[i][category] == label}
            row: dict = {"scenes": len(chosen)}
            for strategy in strategies:
                mine = [t for t in trials if t["strategy"] == strategy and t["scene"] in chosen]
                times = [t["grasp_time_s"] for t in mine if t["success"]]
                row[strategy] = {
                    "successes": len(times),
                    "trials": len(mine),
                    "grasp_time_median_s": statistics.median(times) if times else None,
                }
            rows[label] = row
        breakdown[category] = rows
    return breakdown


def worst_category(breakdown: dict[str, dict[str, dict]], strategy: str) -> tuple[str, str] | None:
    """The category and label where `strategy` succeeded least often (among equals, the most
    trials, then the first in the report's order); None without trials."""
    cells = []
    for order, (category, rows) in enumerate(breakdown.items()):
        for label, row in rows.items():
            cell = row[strategy]
            if cell["trials"]:
                rate = cell["successes"] / cell["trials"]
                cells.append((rate, -cell["trials"], order, category, label))
    return min(cells, key=lambda c: c[:3])[3:] if cells else None


def category_table(breakdown: dict[str, dict[str, dict]], strategies: Sequence[str]) -> str:
    """The Markdown table: a row per category and label, a column per strategy."""
    lines = [
        "| category | label | scenes | " + " | ".join(strategies) + " |",
        "|---|---|---|" + "---|" * len(strategies),
    ]
    for category, rows in breakdown.items():
        for label, row in rows.items():
            cells = [_cell(row[s]) for s in strategies]
            lines.append(f"| {category} | {label} | {row['scenes']} | " + " | ".join(cells) + " |")
    for strategy in strategies:
        worst = worst_category(breakdown, strategy)
        if worst is not None:
            cell = breakdown[worst[0]][worst[1]][strategy]
            lines.append(
                f"\nWorst for {strategy}: {worst[0]} {worst[1]} "
                f"({cell['successes']}/{cell['trials']})."
            )
    return "\n".join(lines)


def _cell(cell: dict) -> str:
    time = cell["grasp_time_median_s"]
    return f"{cell['successes']}/{cell['trials']}" + ("" if time is None else f", {time:.2f} s")


def _bin(value: float, edges: Sequence[float], unit: str) -> str:
    """The label of the bin of `edges` that `value` falls in."""
    return _bins(edges, unit)[int(np.searchsorted(edges, value, side="right"))]


def _member(config, model, named: Mapping[str, dict]) -> str:
    """The name of the set member `config` is: 'default', a name of `named`, or 'other'."""
    if config == model():
        return "default"
    return next((name for name, keys in named.items() if config == model(**keys)), "other")


def _on_the_way(xy: np.ndarray, bear: np.ndarray) -> bool:
    distance = float(np.linalg.norm(bear))
    along = float(xy @ bear) / distance
    side = abs(float(bear[0] * xy[1] - bear[1] * xy[0])) / distance
    return 0.0 < along < distance - NEAR_BEAR and side < WAY_HALF_WIDTH


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
