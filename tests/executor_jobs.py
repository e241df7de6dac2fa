"""Cheap jobs for the executors' tests: each behaves as its plan says, counting its attempts in
marker files (the only state two worker processes share)."""

from __future__ import annotations

import os
from pathlib import Path

PLANS = ("ok", "raise_once", "raise", "die_once", "die")


def scripted(folder: str, job: tuple[str, str]) -> str:
    """Job (name, plan): return the name, or raise or kill the worker as the plan says."""
    name, plan = job
    tries = Path(folder) / name
    with tries.open("a") as marks:
        marks.write("x")
    first = tries.read_text() == "x"
    if plan == "raise" or (plan == "raise_once" and first):
        raise ValueError(f"{name} is broken")
    if plan == "die" or (plan == "die_once" and first):
        os._exit(3)
    return name


def fake_trial(_detectors: dict, job: tuple[str, int, str, int, str]) -> dict:
    """A dynamic-grasp trial's record, made up from its scene and strategy in microseconds;
    scene 1's two-stage trial raises every time."""
    _family, _seed, _compute, index, strategy = job
    if (index, strategy) == (1, "two-stage"):
        raise ValueError("two-stage cannot grasp scene 1")
    success = (index + len(strategy)) % 3 != 0
    return {
        "scene": index,
        "distance_m": 3.0,
        "success": success,
        "strategy": strategy,
        "grasp_time_s": 5.0 + index if success else None,
        "failure": None if success else "not_detected",
        "base_error_m": 0.1,
    }


def slow_grasp_trial(_detectors: dict, job: tuple[str, int, str, int, str]) -> dict:
    """Every trial a success in 99 s: tells which run measured a trial."""
    _family, _seed, _compute, index, strategy = job
    return {
        "scene": index,
        "distance_m": 3.0,
        "success": True,
        "strategy": strategy,
        "grasp_time_s": 99.0,
        "failure": None,
        "base_error_m": 0.1,
    }


def torch_threads(_shared: None, _job: int) -> int:
    """How many threads torch would use in this worker (it reads OMP_NUM_THREADS on import)."""
    import torch

    return torch.get_num_threads()


def fake_sensitivity_trial(_detectors: dict, job: tuple[int, str, dict]) -> dict:
    """A sensitivity trial's record, made up from its scene's physics: the pads hold from
    friction 1.0 up; a heavier bear takes longer; scene 1 of a 0.4 kg bear raises every time."""
    index, digest, data = job
    physics = data["physics"]
    if (index, physics["bear_mass"]) == (1, 0.4):
        raise ValueError("the 0.4 kg bear breaks scene 1")
    success = physics["pad_friction"] >= 1.0
    return {
        "scene": index,
        "scene_sha256": digest,
        "distance_m": 3.0,
        "success": success,
        "strategy": "continuous",
        "grasp_time_s": 5.0 + 10.0 * physics["bear_mass"] + index if success else None,
        "failure": None if success else "slipped",
        "base_error_m": 0.1,
    }


def fake_fault_trial(_detectors: dict, job: tuple) -> dict:
    """A faults-benchmark trial's record, made up from its fault: a stumble is walked off; a
    cut connection ends the run 0.2 s after it, Spot told nothing."""
    fault, _seed, _compute, index, strategy = job
    cut = fault == "connection_cut"
    link = {"ended_after_s": 0.2, "commands_after": 0, "spot_stopped": None}
    return {
        "fault": fault,
        "scene": index,
        "distance_m": 3.0,
        "success": not cut,
        "strategy": strategy,
        "grasp_time_s": None if cut else 8.0 + index,
        "failure": "spot_connection_lost: UNAVAILABLE" if cut else None,
        "base_error_m": 0.1,
        "faults": {} if cut else {fault: {"first_s": 3.0, "count": 1}},
        **({"link_fault": {"fault": fault, "sim_time_s": 3.5, **link}} if cut else {}),
    }
