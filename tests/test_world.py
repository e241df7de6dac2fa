"""Scenes become worlds faithfully: objects stand where the scene puts them, at rest."""

from __future__ import annotations

import numpy as np
import pytest

from spotgrasp.config import OBJECT_CLASSES
from spotgrasp.sim.world import World


@pytest.mark.parametrize("object_class", OBJECT_CLASSES)
def test_objects_rest_upright_where_the_scene_puts_them(make_scene, object_class):
    scene = make_scene([{"name": "bear", "class": object_class, "x": 2.0, "y": -0.7, "yaw": 0.9}])
    with World(scene) as world:  # settles 0.5 s
        before = world.object_pose("bear")
        world.run(1.0)
        after = world.object_pose("bear")
        low, high = world.sim.client.getAABB(world.objects["bear"])
    np.testing.assert_allclose(after.position[:2], [2.0, -0.7], atol=0.005)
    assert low[2] == pytest.approx(0.0, abs=0.01), "resting on the floor"
    assert np.linalg.norm(after.position - before.position) < 0.002, "at rest"
    assert after.rotation.apply([0, 0, 1])[2] > 0.99, "upright"
    assert high[2] > 0.05
