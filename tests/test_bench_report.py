"""The dynamic benchmark's report gives the command that reproduces it."""

from __future__ import annotations

import pytest

from spotgrasp.bench_dynamic import _report, dynamic_table
from spotgrasp.provenance import machine_info


def report(strategies: tuple[str, ...]) -> dict:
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
    return {**_report(trials, 1, 0, strategies, 2, {}), **machine_info(), "complete": True}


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
