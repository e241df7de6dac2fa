"""A trial's time budget (bench/budget.py): a lower bound on any strategy's grasp time, from the
true positions and the robot's limits. It must never exceed a grasp that happened, and the
reach it assumes must cover every bear the stationary grasp lifted."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from spotgrasp.bench.budget import BEAR_HEIGHT, arm_reach, lower_bound
from spotgrasp.bench.standard import random_scene
from spotgrasp.robot import DEFAULT_BASE_LIMITS

RESULTS = Path(__file__).resolve().parents[1] / "bench" / "results"


def test_the_reach_covers_every_bear_the_stationary_grasp_lifted():
    rows = json.loads((RESULTS / "stationary_grasp_map.json").read_text())["rows"]
    farthest = max(math.hypot(r["x"], r["y"]) for r in rows if r["success"])
    assert farthest <= arm_reach(BEAR_HEIGHT) < farthest + 0.2
    assert arm_reach(0.05) < arm_reach(BEAR_HEIGHT)  # lower down, less reach


def test_a_bear_within_reach_needs_no_walk_and_one_farther_the_trapezoid(make_scene):
    near = lower_bound(make_scene([{"name": "bear", "class": "teddy_bear", "x": 0.9, "y": 0}]))
    assert near.walk_m == 0.0 and near.walk_s == 0.0
    assert near.total_s == pytest.approx(near.close_s + near.lift_s)
    far = lower_bound(make_scene([{"name": "bear", "class": "teddy_bear", "x": 4.0, "y": 0}]))
    limits = DEFAULT_BASE_LIMITS
    assert far.walk_m == pytest.approx(4.0 - arm_reach(BEAR_HEIGHT))
    cruise = far.walk_m / limits.forward + limits.forward / limits.linear_accel
    assert far.walk_s == pytest.approx(cruise)


def test_no_grasp_of_a_sealed_run_beat_its_lower_bound():
    """469 grasps of seed 20261225 (all three strategies): each took longer than its bound."""
    lines = (RESULTS / "sealed_20261225" / "dynamic_grasp.trials.jsonl").read_text().splitlines()
    trials = [t for t in map(json.loads, lines[1:]) if t["success"]]
    scenes = {t["scene"] for t in trials}
    bounds = {i: lower_bound(random_scene(20261225, i)).total_s for i in scenes}
    ratios = [t["grasp_time_s"] / bounds[t["scene"]] for t in trials]
    assert len(ratios) == 469
    assert min(ratios) > 1.0
