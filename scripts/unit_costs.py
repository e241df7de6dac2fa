"""What one unit of a search's work costs on this machine: one damped-least-squares IK iteration
and one collision check of the arm in the planning scene (tasks/compute.py charges each search
by these, IK_ITERATION_US and COLLISION_CHECK_US).

A developer tool, not part of `make test`; run it on a quiet machine and copy the medians:

    .venv/bin/python scripts/unit_costs.py

IK iterations are `ik.solve_one`'s, from the look pose towards random reachable tool poses
(forward kinematics, the Jacobian, a 6x6 solve each), timed whole and divided by their count.
Collision checks test random arm states with Spot standing in the planning scene and a
bear-sized box 0.8 m ahead. Each is timed in rounds on one thread; the median of the rounds is
printed in microseconds.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from spotgrasp.config import parse_scene
from spotgrasp.geometry import SE2
from spotgrasp.planning import ik
from spotgrasp.planning.work import Work
from spotgrasp.sim.kinematics import load_arm_chain
from spotgrasp.sim.planning_scene import OBJECT_PADDING, PlanningScene
from spotgrasp.sim.robot import LOOK_POSE
from spotgrasp.sim.world import World

BEAR_BOX = ((0.8, 0.0, 0.14), (0.1, 0.1, 0.14))  # centre and half extents, m, body frame


def ik_iteration_us(limits: ik.Limits, rng: np.random.Generator, targets: int) -> float:
    chain = load_arm_chain()
    poses = [ik.forward(chain, rng.uniform(limits.lower, limits.upper)) for _ in range(targets)]
    work = Work()
    started = time.perf_counter()
    for pose in poses:
        ik.solve_one(chain, pose, np.asarray(LOOK_POSE, dtype=float), limits, work)
    return 1e6 * (time.perf_counter() - started) / work.ik_iterations


def collision_check_us(limits: ik.Limits, rng: np.random.Generator, states: int) -> float:
    with PlanningScene() as scene:
        scene.set_base(SE2(0.0, 0.0, 0.0))
        centre, half_extents = (np.array(v) for v in BEAR_BOX)
        scene.set_object(centre=centre, half_extents=half_extents, yaw=0.0, padding=OBJECT_PADDING)
        free = scene.collision_fn()
        qs = rng.uniform(limits.lower, limits.upper, size=(states, len(limits.lower)))
        started = time.perf_counter()
        for q in qs:
            free(q)
        return 1e6 * (time.perf_counter() - started) / states


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    # a world only to read the arm's joint limits from its URDF, as the robot reports them
    far_bear = {"name": "bear", "class": "teddy_bear", "x": 5.0, "y": 5.0}
    scene = parse_scene({"name": "limits", "objects": [far_bear], "target": "bear"})
    with World(scene, settle=False) as world:
        limits = ik.planning_limits(world.robot.arm_limits)
    rng = np.random.default_rng(0)
    ik_us = [ik_iteration_us(limits, rng, 100) for _ in range(args.rounds)]
    check_us = [collision_check_us(limits, rng, 2000) for _ in range(args.rounds)]
    for name, rounds in (("IK_ITERATION_US", ik_us), ("COLLISION_CHECK_US", check_us)):
        listed = ", ".join(f"{r:.0f}" for r in rounds)
        print(f"{name} = {statistics.median(rounds):.0f}  (rounds: {listed})")


if __name__ == "__main__":
    main()
