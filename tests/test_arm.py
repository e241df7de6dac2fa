"""Arm and gripper control: trajectories are tracked within the Kinova's limits; the gripper
opens and closes over its whole stroke, and says when its fingers have stopped."""

from __future__ import annotations

import numpy as np
import pytest

from spotgrasp.sim.robot import FINGER_OPEN, HOME_POSE, LOOK_POSE
from spotgrasp.sim.simulated import SimulatedRobot
from spotgrasp.sim.world import World
from spotgrasp.tasks.execution import FingerWatch


@pytest.fixture(scope="module")
def world(make_scene):
    with World(make_scene()) as w:
        yield w


def test_move_arm_reaches_target_within_velocity_limits(world):
    robot = world.robot
    trajectory = robot.move_arm_to(HOME_POSE)
    peak = np.zeros(7)
    while not robot.arm_done():
        world.step()
        peak = np.maximum(peak, np.abs(robot.arm_velocities()))
    world.run(0.3)
    np.testing.assert_allclose(robot.arm_positions(), HOME_POSE, atol=0.01)
    assert np.all(peak <= robot.arm_limits.velocity * 1.02)
    assert peak.max() > 0.3 * robot.arm_limits.velocity.max(), "the move is not needlessly slow"
    assert trajectory.duration < 6.0


def test_arm_holds_its_pose_against_gravity(world):
    robot = world.robot
    robot.move_arm_to(LOOK_POSE)
    while not robot.arm_done():
        world.step()
    world.run(2.0)
    np.testing.assert_allclose(robot.arm_positions(), LOOK_POSE, atol=0.01)


def test_gripper_opens_and_closes_to_its_stroke(world):
    robot = world.robot
    robot.close_gripper(force=40.0)
    world.run(1.0)
    assert robot.gripper_opening() == pytest.approx(0.0, abs=0.002)
    robot.open_gripper()
    world.run(1.0)
    assert robot.gripper_opening() == pytest.approx(2 * FINGER_OPEN, abs=0.002)


@pytest.mark.parametrize("close", [True, False])
def test_finger_watch_says_stopped_once_the_fingers_end_their_stroke(world, close):
    """Closing on nothing, the fingers travel the whole stroke (0.085 m at 0.15 m/s: 0.57 s)
    before the watch says they stopped; opening again, the same."""
    robot = world.robot
    moves = [robot.open_gripper, lambda: robot.close_gripper(force=40.0)]
    first, second = moves if close else moves[::-1]
    first()
    world.run(1.0)
    second()
    watch, began = FingerWatch(SimulatedRobot(world)), world.time
    while not watch.stopped():
        world.step()
        assert world.time - began < 1.0, "the watch never says the fingers stopped"
    assert world.time - began > 0.5
    assert robot.gripper_opening() == pytest.approx(0.0 if close else 2 * FINGER_OPEN, abs=0.003)


def test_a_repeated_sample_holds_still_instead_of_sending_nan():
    """A trajectory ending on a repeated sample (a zero-length last segment) must not make 0/0
    velocities: pybullet turns a NaN motor target into a diverged simulation."""
    from spotgrasp.sim.robot import ArmTrajectory

    q = np.linspace(0.0, 0.6, 7)
    trajectory = ArmTrajectory(np.array([0.0, 0.5, 1.0, 1.0]), np.stack([q, q + 0.1, q, q]))
    for t in (0.0, 0.25, 0.5, 0.75, 1.0, 2.0):
        position, velocity = trajectory.sample(t)
        assert np.all(np.isfinite(position)) and np.all(np.isfinite(velocity))
