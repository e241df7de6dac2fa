"""Spot's odometry drifts from the truth at its named rate as it walks (sim/odometry.py), and
everything the robot reports of itself, its cameras included, is in odometry's frame."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spotgrasp.geometry import SE2
from spotgrasp.perception.detection.oracle import box_from_mask
from spotgrasp.perception.localisation.localise import measure
from spotgrasp.sim.base_controller import BaseStatus
from spotgrasp.sim.cameras import CAMERAS
from spotgrasp.sim.odometry import HEADING_SHARE
from spotgrasp.sim.world import World

FAR_BEAR = [{"name": "bear", "class": "teddy_bear", "x": 8.0, "y": 3.0}]
# 1.2 m ahead of Spot's front-left camera once Spot has walked WALK (configs/spot_camera_teddy)
BEAR_AHEAD = [{"name": "bear", "class": "teddy_bear", "x": 4.2, "y": -0.25}]
WALK = SE2(3.0, 0.0, 0.0)


def walk_to(world: World, goal: SE2, timeout: float = 20.0) -> None:
    world.robot.command_base_goal(goal)
    for _ in range(int(timeout / world.sim.timestep)):
        world.step()
        if world.robot.base_status() is BaseStatus.AT:
            return
    raise AssertionError(f"Spot did not reach {goal} in {timeout} s")


def test_without_drift_odometry_is_the_truth(make_scene):
    with World(make_scene(FAR_BEAR)) as world:
        robot = world.robot
        walk_to(world, robot.base_pose().compose(WALK))
        assert robot.base_pose() == robot.true_base_pose()
        body, truth = robot.body_pose(), robot.link_pose("body")
        assert np.array_equal(body.position, truth.position)
        assert np.array_equal(body.quaternion, truth.quaternion)


@pytest.mark.parametrize("rate", [0.01, 0.02])
def test_odometry_drifts_by_its_rate_of_the_distance_walked(make_scene, rate):
    """Spot walks 3 m to a goal in odometry's frame and believes it is there; truly it is off
    by about the rate times the distance (with what its heading's drift adds) and its heading
    by HEADING_SHARE of that per metre, and its cameras are posed where odometry puts them,
    not where they are."""
    with World(make_scene(FAR_BEAR, odometry_drift=rate)) as world:
        robot = world.robot
        goal = robot.base_pose().compose(WALK)
        walk_to(world, goal)
        believed, true = robot.base_pose(), robot.true_base_pose()
        assert math.hypot(believed.x - goal.x, believed.y - goal.y) < 0.02
        off = math.hypot(believed.x - true.x, believed.y - true.y)
        walked = math.hypot(true.x, true.y)  # from the origin, where Spot started
        assert rate * walked < off < 2.0 * rate * walked
        heading = abs(believed.relative_to(true).yaw)
        assert heading == pytest.approx(HEADING_SHARE * rate * walked, rel=0.1)
        frame = world.capture("wrist")
        truth = robot.link_pose(CAMERAS["wrist"].image_link).position
        np.testing.assert_allclose(frame.image_pose.position[2], truth[2], atol=1e-9)
        assert np.linalg.norm(frame.image_pose.position - truth) > 0.5 * rate * walked
        odometry = robot.odometry.error.to_pose(0.0)
        np.testing.assert_allclose(frame.image_pose.position, odometry.apply(truth), atol=1e-9)


def test_what_the_cameras_see_is_placed_where_odometry_puts_it(make_scene):
    """The frames are rendered where the cameras are and posed where odometry has them: the
    bear, localised after a drifting walk, is where odometry's frame puts the true bear, not
    where it truly is (rendered from the believed pose, it was 4 cm off both)."""
    with World(make_scene(BEAR_AHEAD, odometry_drift=0.02)) as world:
        robot = world.robot
        walk_to(world, robot.base_pose().compose(WALK))
        frame = world.capture("spot_left", segmentation=True)
        box = box_from_mask(frame.image_segmentation, world.objects["bear"])
        measured = measure(frame, box, "teddy_bear")
        truth = world.object_pose("bear").position
        in_odometry = robot.odometry.error.to_pose(0.0).apply(truth)
    assert measured is not None and measured.method == "depth"
    assert np.linalg.norm(measured.position - in_odometry) < 0.02
    assert np.linalg.norm(in_odometry - truth) > 0.05
