"""Shared helpers: small scenes built in code, so each test states the geometry it relies on."""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from spotgrasp.config import SceneConfig, parse_scene

TESTS = Path(__file__).resolve().parent


def _scene(
    objects: list[dict[str, Any]] | None = None,
    *,
    target: str = "bear",
    base_tracking: str = "none",
    depth: str = "none",
    sway: float = 1.0,
    odometry_drift: float = 0.0,
    seed: int = 0,
    **extra: Any,
) -> SceneConfig:
    objects = objects or [{"name": "bear", "class": "teddy_bear", "x": 3.0, "y": 0.0}]
    return parse_scene(
        {
            "name": "test",
            "seed": seed,
            "objects": objects,
            "target": target,
            "noise": {
                "base_tracking": base_tracking,
                "depth": depth,
                "sway": sway,
                "odometry_drift": odometry_drift,
            },
            **extra,
        }
    )


@pytest.fixture(scope="session")
def make_scene() -> Callable[..., SceneConfig]:
    """Build a scene: `make_scene([{name, class, x, y}], base_tracking=..., sway=...)`."""
    return _scene


@pytest.fixture(scope="session")
def ray_cluster():
    """One local Ray cluster of 2 CPUs for the session; its workers import the test jobs."""
    ray = pytest.importorskip("ray")
    path = os.pathsep.join([str(TESTS), *sys.path])
    ray.init(
        num_cpus=2,
        include_dashboard=False,
        log_to_driver=False,
        runtime_env={"env_vars": {"PYTHONPATH": path}},
    )
    yield
    ray.shutdown()


@pytest.fixture(params=["egl", "tiny"])
def open_world(request, make_scene):
    """`open_world(objects, **scene keys)` opens an unsettled world on each renderer in turn,
    skipping where it cannot load; the worlds are closed after the test."""
    from spotgrasp.sim.world import World

    worlds = []

    def make(objects: list[dict[str, Any]], **extra: Any):
        world = World(make_scene(objects, sim={"renderer": request.param}, **extra), settle=False)
        worlds.append(world)
        if world.sim.renderer != request.param:
            pytest.skip(f"the {request.param} renderer is not available here")
        return world

    yield make
    for world in worlds:
        world.close()
