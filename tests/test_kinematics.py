"""The robot model against FACTS.md: arm kinematics, limits, masses, camera mounts, look pose."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spotgrasp.geometry import SE2
from spotgrasp.sim.cameras import CAMERAS
from spotgrasp.sim.robot import ARM_JOINTS, LOOK_POSE
from spotgrasp.sim.world import World

MM = 1e-3


@pytest.fixture(scope="module")
def world(make_scene):
    with World(make_scene(), settle=False) as w:
        yield w


def set_arm(world: World, q) -> None:
    for name, value in zip(ARM_JOINTS, q, strict=True):
        world.sim.client.resetJointState(world.robot.body, world.robot._joint[name], value)


def in_arm_base(world: World, link: str):
    return world.robot.link_pose("base_link").inverse() @ world.robot.link_pose(link)


def test_zero_pose_end_effector_matches_facts(world):
    set_arm(world, [0.0] * 7)
    ee = in_arm_base(world, "end_effector_link")
    np.testing.assert_allclose(ee.position, [0.0, -0.02485, 1.18739], atol=1 * MM)
    np.testing.assert_allclose(ee.rotation.apply([0, 0, 1]), [0, 0, 1], atol=1e-4)


def test_reach_from_shoulder_axis_to_flange_is_902_mm(world):
    set_arm(world, [0.0] * 7)
    shoulder = in_arm_base(world, "half_arm_1_link").position  # joint_2's frame lies on its axis
    flange = in_arm_base(world, "end_effector_link").position
    assert np.linalg.norm(flange - shoulder) == pytest.approx(0.9026, abs=1 * MM)


def test_joint_limits_velocities_and_efforts_match_facts(world):
    limits = world.robot.arm_limits
    bounded = {1: 2.41, 3: 2.66, 5: 2.23}  # joint_2, joint_4, joint_6
    for i in range(7):
        if i in bounded:
            assert limits.lower[i] == pytest.approx(-bounded[i])
            assert limits.upper[i] == pytest.approx(bounded[i])
        else:
            assert math.isinf(limits.lower[i]) and math.isinf(limits.upper[i])
    np.testing.assert_allclose(limits.velocity, [1.3963] * 4 + [1.2218] * 3)
    np.testing.assert_allclose(limits.effort, [39] * 4 + [9] * 3)


def test_arm_mass_is_8_19_kg(world):
    client, body = world.sim.client, world.robot.body
    links = [
        "base_link",
        "shoulder_link",
        "half_arm_1_link",
        "half_arm_2_link",
        "forearm_link",
        "spherical_wrist_1_link",
        "spherical_wrist_2_link",
        "bracelet_link",
    ]
    total = sum(client.getDynamicsInfo(body, world.robot.links[name])[0] for name in links)
    assert total == pytest.approx(8.19, abs=0.01)


def test_wrist_cameras_look_along_the_tool_and_sit_3_cm_apart(world):
    colour = in_arm_base(world, "end_effector_link").inverse() @ in_arm_base(
        world, "camera_color_frame"
    )
    depth = in_arm_base(world, "end_effector_link").inverse() @ in_arm_base(
        world, "camera_depth_frame"
    )
    np.testing.assert_allclose(colour.position, [0, 0.05639, -0.00305], atol=0.1 * MM)
    np.testing.assert_allclose(colour.rotation.apply([0, 0, 1]), [0, 0, 1], atol=1e-6)
    assert np.linalg.norm(depth.position - colour.position) == pytest.approx(0.0297, abs=1 * MM)


@pytest.mark.parametrize(
    ("camera", "position", "axis"),
    [
        ("spot_left", (0.416, 0.039, 0.024), (0.782, -0.516, -0.349)),
        ("spot_right", (0.417, -0.036, 0.025), (0.778, 0.513, -0.364)),
    ],
)
def test_spot_depth_cameras_mounted_as_on_the_real_robot(world, camera, position, axis):
    spec = CAMERAS[camera]
    pose = world.robot.link_pose("body").inverse() @ world.robot.link_pose(spec.depth_link)
    np.testing.assert_allclose(pose.position, position, atol=0.1 * MM)
    np.testing.assert_allclose(
        pose.rotation.apply([0, 0, 1]), np.array(axis) / np.linalg.norm(axis), atol=1e-3
    )
    # rolled ~90 degrees: the raw image's x axis points down, so raw images come out rotated
    assert pose.rotation.apply([1, 0, 0])[2] < -0.9


def test_look_pose_sees_the_floor_from_1_5_to_5_m_ahead(world):
    set_arm(world, LOOK_POSE)
    assert world.robot.base_pose() == SE2(0.0, 0.0, 0.0)
    spec = CAMERAS["wrist"]
    pose = world.robot.link_pose(spec.image_link)
    lens = spec.image
    centre_column = lens.cx
    reach = []
    for row in (lens.height - 0.5, 0.5):  # bottom and top of the image
        ray = pose.rotation.apply(lens.rays(np.array([[centre_column, row]]))[0])
        assert ray[2] < 0, "the ray must reach the floor"
        reach.append(pose.position[0] + ray[0] * pose.position[2] / -ray[2])
    near, far = reach
    assert near <= 1.55 and far >= 5.0
