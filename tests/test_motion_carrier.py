"""Objects that move (scene key `objects[i].motion`, sim/carrier.py): carried along the floor at
their velocity within their window, then resting; let go once lifted; a distractor carried by
its motion is not counted as pushed; a motion with a typo is refused with its key path."""

from __future__ import annotations

import re

import numpy as np
import pytest
import torchvision  # noqa: F401 (before this process's first EGL world: after it, it segfaults)

from spotgrasp.config import ConfigError
from spotgrasp.sim.carrier import LET_GO_LIFT
from spotgrasp.sim.world import World

MOVING = {"velocity": [0.0, 0.3], "start_s": 0.5, "duration_s": 2.0}


def bear(**motion) -> list[dict]:
    return [{"name": "bear", "class": "teddy_bear", "x": 3.0, "y": 0.0, "motion": motion}]


def position(world: World, name: str) -> np.ndarray:
    return world.object_pose(name).position


@pytest.mark.parametrize(
    ("motion", "message"),
    [
        ({"velocity": [0.0, 0.3], "duraton_s": 2.0}, "objects[0].motion.duraton_s: unknown key"),
        ({"velocity": [0.3], "duration_s": 2.0}, "objects[0].motion.velocity: too few items"),
        ({"velocity": [0.0, 1.5], "duration_s": 2.0}, "velocity: must be at most 1 m/s"),
        ({"velocity": [0.0, 0.3]}, "objects[0].motion.duration_s: missing"),
    ],
)
def test_a_motion_with_a_typo_is_refused_with_its_key_path(make_scene, motion, message):
    with pytest.raises(ConfigError, match=re.escape(message)):
        make_scene(bear(**motion))


def test_a_moving_bear_goes_at_its_velocity_in_its_window_then_rests(make_scene):
    with World(make_scene(bear(**MOVING))) as world:
        start = position(world, "bear")
        world.run(0.5)
        assert np.linalg.norm(position(world, "bear") - start) < 0.01  # not yet
        world.run(2.0)
        carried = position(world, "bear") - start
        assert carried[1] == pytest.approx(0.6, abs=0.05)
        assert abs(carried[0]) < 0.05
        assert world.object_pose("bear").rotation.as_matrix()[2, 2] > 0.9  # upright
        world.run(1.0)
        assert np.linalg.norm(position(world, "bear") - start - carried) < 0.05  # at rest
        assert world.verdict().lift_m < 0.01


def test_a_lifted_bear_is_let_go(make_scene):
    with World(make_scene(bear(velocity=[0.3, 0.0], duration_s=10.0))) as world:
        world.run(0.5)
        client, body = world.sim.client, world.objects["bear"]
        up, orientation = client.getBasePositionAndOrientation(body)
        client.resetBasePositionAndOrientation(
            body, (up[0], up[1], up[2] + 2 * LET_GO_LIFT), orientation
        )
        world.step()
        assert not world.carriers["bear"].driving
        assert client.getNumConstraints() == 0  # nothing but friction holds a lifted bear


def test_a_distractor_carried_by_its_motion_is_not_pushed(make_scene):
    objects = [
        {"name": "bear", "class": "teddy_bear", "x": 3.0, "y": 0.0},
        {"name": "duck1", "class": "duck", "x": 2.5, "y": 1.0, "motion": MOVING},
    ]
    with World(make_scene(objects)) as world:
        start = position(world, "duck1")
        world.run(3.0)
        assert np.linalg.norm(position(world, "duck1") - start) > 0.5
        assert world.verdict().moved_m["duck1"] < 0.05
