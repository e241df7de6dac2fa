"""The strategies and the tasks drive a `Robot` (spotgrasp/robot.py) and never reach past it
(DESIGN §1): no module under strategies/ or tasks/ imports the simulator, pybullet, the Spot
backend or a layer above them, and no task imports a strategy (the strategies are built of
tasks). Every import is read from the source (ast), those inside functions and TYPE_CHECKING
blocks too."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from imports import import_statements

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "spotgrasp"
LAYERS = ("strategies", "tasks")  # each above the next
# what a strategy or task may not import: the simulator and the Spot backend (the robot's
# implementations), the layers above them (the commands, the compositions, the benchmarks),
# and pybullet's own modules; a task, not the strategies either
FORBIDDEN_PARTS = {"sim", "spot", "cli", "deploy", "inprocess", "bench"}
FORBIDDEN_TO = {"strategies": FORBIDDEN_PARTS, "tasks": FORBIDDEN_PARTS | {"strategies"}}
FORBIDDEN_LIBRARIES = {"pybullet", "pybullet_data", "pybullet_utils"}


def imported_modules(source: str, module: str) -> set[str]:
    """Every module `source` (the text of module `module`, dotted) imports; `from a import b`
    names both `a` and `a.b`."""
    found: set[str] = set()
    for base, names in import_statements(ast.parse(source), module):
        found.update([base, *(f"{base}.{name}" for name in names)])
    return found


def forbidden(name: str, layer: str) -> bool:
    """Whether a module of `layer` may not import the module `name`."""
    top, _, rest = name.partition(".")
    if top != "spotgrasp":
        return top in FORBIDDEN_LIBRARIES
    part = rest.partition(".")[0]
    return part in FORBIDDEN_TO[layer]


def forbidden_imports(source: str, module: str) -> list[str]:
    """What `source`, the text of module `module` (of one of LAYERS), imports that it may not."""
    layer = module.split(".")[1]
    return sorted(name for name in imported_modules(source, module) if forbidden(name, layer))


@pytest.mark.parametrize(
    "source",
    [
        "from spotgrasp.sim.world import World",
        "import pybullet as p",
        "from ..sim import simulated",
        "from .. import sim",
        "def f():\n    from spotgrasp.spot.backend import SpotRobot",
        "if TYPE_CHECKING:\n    from spotgrasp.sim.cameras import CameraFrame",
        "from spotgrasp.inprocess.runs import run_dynamic_grasp",
        "from spotgrasp.bench.dynamic import run_trial",
    ],
)
def test_the_check_sees_a_task_reaching_into_the_simulator(source):
    assert forbidden_imports(source, "spotgrasp.tasks.example")


def test_the_check_sees_a_task_reaching_up_into_a_strategy():
    source = "from spotgrasp.strategies.session import Session"
    assert forbidden_imports(source, "spotgrasp.tasks.example")
    assert forbidden_imports(source, "spotgrasp.strategies.example") == []


def test_the_check_lets_the_robots_vocabulary_through():
    source = "from spotgrasp.robot import HOME_POSE, Robot\nfrom . import outcome\nimport numpy"
    assert forbidden_imports(source, "spotgrasp.tasks.example") == []


@pytest.mark.parametrize("layer", LAYERS)
def test_no_module_imports_the_simulator_pybullet_spot_or_a_layer_above(layer):
    modules = sorted((PACKAGE / layer).glob("*.py"))
    assert len(modules) > 5, f"no modules found under {PACKAGE / layer}"
    offenders = {
        path.name: bad
        for path in modules
        if (bad := forbidden_imports(path.read_text(), f"spotgrasp.{layer}.{path.stem}"))
    }
    assert offenders == {}
