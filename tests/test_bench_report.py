"""The benchmarks' reports: the command that reproduces them, and their intervals."""

from __future__ import annotations

import pytest

from spotgrasp.bench.dynamic import _report, dynamic_table
from spotgrasp.executors import DEFAULT_EXECUTOR, ExecutorConfig
from spotgrasp.provenance import machine_info
from spotgrasp.stats import wilson_interval


def report(
    strategies: tuple[str, ...],
    executor: ExecutorConfig = DEFAULT_EXECUTOR,
    compute: str = "onboard",
) -> dict:
    trials = [
        {
            "scene": 0,
            "strategy": strategy,
            "success": True,
            "grasp_time_s": 7.0,
            "failure": None,
            "base_error_m": 0.1,
            "attempts": 1,
            "phases": {},
        }
        for strategy in strategies
    ]
    summary = _report(
        trials,
        scenes=1,
        seed=0,
        strategies=strategies,
        executor=executor,
        detectors={},
        compute=compute,
    )
    return {**summary, **machine_info(), "complete": True}


@pytest.mark.parametrize(
    "strategies, command",
    [
        (
            ("sequential", "two-stage", "continuous"),
            "`spotgrasp bench --scenes 1 --seed 0 --workers 2`",
        ),
        (
            ("continuous",),
            "`spotgrasp bench --scenes 1 --seed 0 --workers 2 --strategies continuous`",
        ),
    ],
)
def test_the_report_names_the_strategies_when_not_all_ran(strategies, command):
    assert command in dynamic_table(report(strategies))


def test_the_report_says_what_compute_was_charged():
    assert "compute charged `onboard`" in dynamic_table(report(("continuous",)))
    measured = dynamic_table(report(("continuous",), compute="measured"))
    assert "`spotgrasp bench --compute measured --scenes 1 --seed 0" in measured
    assert "compute charged `measured`" in measured


def test_the_report_names_the_ray_cluster_it_ran_on(monkeypatch):
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    started = dynamic_table(report(("continuous",), ExecutorConfig("ray", workers=4)))
    assert "--seed 0 --executor ray --workers 4 --strategies continuous`" in started
    monkeypatch.setenv("RAY_ADDRESS", "head:6379")
    joined = dynamic_table(report(("continuous",), ExecutorConfig("ray", workers=4)))
    assert "--executor ray --address head:6379 --strategies" in joined


def test_wilson_interval_is_sound_at_the_edges_and_for_few_trials() -> None:
    low, high = wilson_interval(199, 200)
    assert low == pytest.approx(0.9722, abs=1e-4) and high == pytest.approx(0.9991, abs=1e-4)
    assert wilson_interval(10, 10) == pytest.approx((0.7225, 1.0), abs=1e-4)
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_the_report_gives_each_grasp_time_against_its_scenes_lower_bound():
    from spotgrasp.bench.budget import lower_bound
    from spotgrasp.bench.standard import random_scene

    ratio = 7.0 / lower_bound(random_scene(0, 0)).total_s
    table = dynamic_table(report(("continuous",)))
    assert f"| {ratio:.2f}x ({ratio:.2f}-{ratio:.2f}) |" in table
