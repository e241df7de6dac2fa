"""Spot's body sways at the gait's rates while it walks, the arm and cameras with it, and is
still when it stands; odometry reports the whole 6-DoF body pose."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spotgrasp.sim.gait import HEAVE_AMPLITUDE, PITCH_AMPLITUDE, ROLL_AMPLITUDE, STRIDE_RATE
from spotgrasp.sim.kinematics import load_arm_chain
from spotgrasp.sim.world import World

FAR_BEAR = [{"name": "bear", "class": "teddy_bear", "x": -6.0, "y": 0.0}]  # out of the way


def sample(world: World, seconds: float) -> dict[str, np.ndarray]:
    """Roll, pitch, body height and tool height, every step, for `seconds`."""
    rows = []
    for _ in range(int(round(seconds / world.sim.timestep))):
        world.step()
        body, tool = world.robot.body_pose(), world.robot.link_pose("tool_frame")
        roll, pitch, _ = body.rotation.as_euler("xyz")
        rows.append((roll, pitch, body.position[2], tool.position[2]))
    roll, pitch, height, tool = np.array(rows).T
    return {"roll": roll, "pitch": pitch, "height": height, "tool": tool}


def spread(values: np.ndarray) -> float:
    return float(values.max() - values.min())


@pytest.fixture(scope="module")
def walking_then_standing(make_scene):
    """1 m/s ahead for 3 s (sampled at full speed), then standing (sampled after the stop)."""
    with World(make_scene(FAR_BEAR)) as world:
        still_before = sample(world, 0.5)
        world.robot.command_base_velocity((1.0, 0.0, 0.0), duration=3.0)
        world.run(0.5)  # up to speed
        walking = sample(world, 2.0)
        world.run(1.5)  # braking, then standing
        standing = sample(world, 1.0)
        yield still_before, walking, standing


def test_the_body_rolls_pitches_and_heaves_at_the_gait_rate_while_walking(walking_then_standing):
    _, walking, _ = walking_then_standing
    assert spread(walking["roll"]) == pytest.approx(2 * ROLL_AMPLITUDE, rel=0.1)
    assert spread(walking["pitch"]) == pytest.approx(2 * PITCH_AMPLITUDE, rel=0.1)
    assert spread(walking["height"]) == pytest.approx(2 * HEAVE_AMPLITUDE, rel=0.1)
    # roll swings once per stride: two sign changes a stride
    roll = walking["roll"]
    crossings = np.count_nonzero(np.signbit(roll[1:]) != np.signbit(roll[:-1]))
    assert crossings == pytest.approx(2 * STRIDE_RATE * 2.0, abs=1.5)
    # the arm rides on the body: the tool moves with it (more than the heave: roll's lever)
    assert spread(walking["tool"]) > 2 * HEAVE_AMPLITUDE


def test_standing_the_body_is_still_at_its_standing_height(walking_then_standing):
    before, _, standing = walking_then_standing
    height = load_arm_chain().body_height
    for still in (before, standing):
        assert max(spread(still[key]) for key in still) < 1e-4
        assert np.abs(still["roll"]).max() < 1e-4 and np.abs(still["pitch"]).max() < 1e-4
        assert still["height"].mean() == pytest.approx(height, abs=1e-4)


def test_sway_zero_walks_level_and_odometry_gives_the_whole_body_pose(make_scene):
    """`noise.sway: 0` turns it off (the sensitivity sweep's zero); the 6-DoF body pose agrees
    with the planar odometry in x, y and heading."""
    with World(make_scene(FAR_BEAR, sway=0.0)) as world:
        world.robot.command_base_velocity((0.8, 0.0, 0.3), duration=2.0)
        world.run(0.8)
        walking = sample(world, 0.8)
        body, base = world.robot.body_pose(), world.robot.base_pose()
    assert max(spread(walking[key]) for key in ("roll", "pitch", "height")) < 1e-4
    assert body.position[:2] == pytest.approx([base.x, base.y], abs=1e-6)
    assert body.rotation.as_euler("xyz")[2] == pytest.approx(base.yaw, abs=1e-6)
    assert math.hypot(base.x, base.y) > 0.5
