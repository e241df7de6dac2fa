"""Spot among objects: its legs push what it walks into; told what its cameras perceive, its own
obstacle avoidance walks round it and still reaches its goal; base goals keep its footprint
clear of perceived objects."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spotgrasp.geometry import SE2
from spotgrasp.planning.base import base_goal, clear_goal
from spotgrasp.sim.avoidance import PADDING, Keepout, clearance, footprint_clear, steer
from spotgrasp.sim.base_controller import BaseStatus
from spotgrasp.sim.world import World

# A box twice the catalogue's (0.32 x 0.22 x 0.18 m): a smaller one on Spot's centre line
# passes between its legs (0.24 m apart)
BOX = {"name": "box1", "class": "box", "x": 1.6, "y": 0.0, "yaw": 0.3, "scale": 2.0}
BEAR = {"name": "bear", "class": "teddy_bear", "x": 3.5, "y": 0.0}
BOX_KEEPOUT = Keepout(1.6, 0.0, 0.2)  # the box's footprint's circumcircle


def walk_through_the_box(make_scene, keepouts) -> tuple[float, float, BaseStatus]:
    """Send Spot to a goal straight beyond the box; how far the box moved, how near the
    footprint came to it, and the walk's status at the end."""
    with World(make_scene([BEAR, BOX])) as world:
        robot = world.robot
        robot.keep_clear_of(keepouts)
        start = world.object_pose("box1").position.copy()
        robot.command_base_goal(SE2(2.8, 0.0, 0.0))
        nearest = math.inf
        for _ in range(int(8.0 / world.scene.sim.timestep)):
            world.step()
            nearest = min(nearest, clearance(robot.base_pose(), BOX_KEEPOUT))
        moved = float(np.linalg.norm(world.object_pose("box1").position - start))
        return moved, nearest, robot.base_status()


def test_spots_legs_push_a_box_it_walks_into(make_scene):
    moved, _, _ = walk_through_the_box(make_scene, [])
    assert moved > 0.1


def test_told_of_the_box_spot_walks_round_it_to_its_goal(make_scene):
    moved, nearest, status = walk_through_the_box(make_scene, [BOX_KEEPOUT])
    assert moved < 0.005
    assert nearest > PADDING / 2, "it kept (most of) its padding"
    assert status == BaseStatus.AT


def test_steering_turns_only_what_would_pass_too_near():
    pose = SE2(0.0, 0.0, 0.0)
    ahead = np.array([1.0, 0.0, 0.0])
    turned = steer(pose, ahead, [Keepout(1.0, 0.0, 0.1)])
    assert turned[0] < 1.0 and abs(turned[1]) > 0.3, "steered round an object dead ahead"
    assert math.isclose(np.hypot(*turned[:2]), 1.0), "at the same speed"
    aside = steer(pose, ahead, [Keepout(1.2, 1.2, 0.1)])
    assert np.allclose(aside, ahead), "one well aside is passed straight"
    behind = steer(pose, ahead, [Keepout(-0.9, 0.0, 0.1)])
    assert np.allclose(behind, ahead), "one behind is walked away from"


@pytest.mark.parametrize("heading_offset", [0.0, 0.2])
def test_a_goal_is_turned_about_the_object_off_a_perceived_box(heading_offset):
    base, bear = SE2(0.0, 0.0, 0.0), np.array([3.0, 0.0])
    straight = base_goal(base, bear, heading_offset=heading_offset)
    box = Keepout(straight.x + 0.1, 0.05, 0.1)  # where Spot would stand
    assert not footprint_clear(straight, [box])
    goal = clear_goal(base, bear, [box], heading_offset=heading_offset)
    assert footprint_clear(goal, [box])
    assert math.isclose(math.hypot(goal.x - bear[0], goal.y - bear[1]), 0.85)
    assert clear_goal(base, bear, [], heading_offset=heading_offset) == straight
