"""Spot's black-box base: reaches its goals within its limits, and misses them like the real one."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spotgrasp.geometry import SE2
from spotgrasp.sim.base_controller import (
    MOVING_ARM,
    STILL_ARM,
    BaseController,
    BaseLimits,
    BaseStatus,
)
from spotgrasp.sim.robot import LOOK_POSE
from spotgrasp.sim.world import World

LIMITS = BaseLimits()
FAR_BEAR = [{"name": "bear", "class": "teddy_bear", "x": -6.0, "y": 0.0}]  # out of the way


def walk(world: World, goal: SE2, *, timeout: float = 15.0, on_step=None) -> list[np.ndarray]:
    """Command a goal and step until Spot reports at_goal; returns body-frame velocities."""
    world.robot.command_base_goal(goal)
    velocities = []
    end = world.time + timeout
    while world.time < end:
        if on_step is not None:
            on_step()
        world.step()
        pose = world.robot.base_pose()
        vx, vy, wz = world.robot.base_velocity_odom()
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        velocities.append(np.array([c * vx + s * vy, -s * vx + c * vy, wz]))
        if world.robot.base_status() is BaseStatus.AT:
            return velocities
    raise AssertionError(f"Spot did not reach {goal} in {timeout} s")


@pytest.fixture(scope="module")
def still_world(make_scene):
    with World(make_scene(FAR_BEAR, base_tracking="none")) as world:
        yield world


@pytest.mark.parametrize(
    "offset",
    [
        SE2(3.0, 0.0, 0.0),
        SE2(0.0, 1.0, 0.0),
        SE2(0.0, 0.0, 2.5),
        SE2(2.0, -1.5, -1.0),
        SE2(-1.0, 0.5, 0.8),
    ],
    ids=["forward", "sideways", "turn", "diagonal", "backwards"],
)
def test_reaches_goal_within_2_cm_and_limits(still_world, offset):
    goal = still_world.robot.base_pose().compose(offset)
    velocities = np.array(walk(still_world, goal))
    final = still_world.robot.base_pose()
    assert math.hypot(final.x - goal.x, final.y - goal.y) < 0.02
    assert abs(final.relative_to(goal).yaw) < 0.02
    peak = np.abs(velocities).max(axis=0)
    assert peak[0] <= LIMITS.forward * 1.01
    assert peak[1] <= LIMITS.sideways * 1.01
    assert peak[2] <= LIMITS.turn * 1.01
    accel = np.diff(velocities, axis=0) / still_world.sim.timestep
    assert np.linalg.norm(accel[:, :2], axis=1).max() <= LIMITS.linear_accel * 1.05
    assert np.abs(accel[:, 2]).max() <= LIMITS.angular_accel * 1.05


def test_reports_going_near_then_at_goal(still_world):
    """From the command on: a loop that asks right after sending a goal must not read the
    last goal's at_goal."""
    robot = still_world.robot
    walk(still_world, robot.base_pose().compose(SE2(0.3, 0.0, 0.0)))
    robot.command_base_goal(robot.base_pose().compose(SE2(1.5, 0.0, 0.0)))
    seen = [robot.base_status()]
    for _ in range(2400):
        still_world.step()
        status = robot.base_status()
        if not seen or seen[-1] is not status:
            seen.append(status)
        if status is BaseStatus.AT:
            break
    assert seen == [BaseStatus.GOING, BaseStatus.NEAR, BaseStatus.AT]


def test_velocity_command_holds_then_stops(still_world):
    robot = still_world.robot
    start = robot.base_pose()
    robot.command_base_velocity((0.5, 0.0, 0.0), duration=2.0)
    still_world.run(4.0)
    moved = robot.base_pose().relative_to(start)
    # 2 s at 0.5 m/s, plus the ramps at 4 m/s^2 (they cancel out to first order)
    assert moved.x == pytest.approx(1.0, abs=0.05)
    assert np.abs(robot.base_velocity_odom()).max() < 1e-3


def walk_errors(world: World, *, arm_moving: bool, walks: int) -> np.ndarray:
    """Lateral and longitudinal end-pose error (m) of `walks` 3 m walks, in each walk's frame."""
    robot = world.robot
    reach_right = [(0.6, 0.6, math.pi, -1.9, 0.0, -0.6, math.pi / 2), LOOK_POSE]

    def keep_arm_moving():
        if robot.arm_done():
            robot.move_arm_to(reach_right[0])
            reach_right.reverse()

    errors = []
    for i in range(walks):
        start = robot.base_pose()
        heading = start.yaw + math.pi if i % 2 else start.yaw  # walk back and forth
        goal = SE2(start.x + 3.0 * math.cos(heading), start.y + 3.0 * math.sin(heading), heading)
        walk(world, goal, on_step=keep_arm_moving if arm_moving else None)
        local = robot.base_pose().relative_to(goal)
        errors.append((local.y, local.x))
    return np.array(errors)


@pytest.mark.parametrize(
    ("arm_moving", "row"), [(False, STILL_ARM), (True, MOVING_ARM)], ids=["still", "arm"]
)
def test_seed_noise_reproduces_table_5_4(make_scene, arm_moving, row):
    """100 walks: means within 5 cm and spreads within 30% of the report's Table 5.4."""
    with World(make_scene(FAR_BEAR, base_tracking="seed", seed=11)) as world:
        errors = walk_errors(world, arm_moving=arm_moving, walks=100)
    lateral, longitudinal = errors[:, 0], errors[:, 1]
    assert lateral.mean() == pytest.approx(row.lateral_mean, abs=0.05)
    assert longitudinal.mean() == pytest.approx(row.longitudinal_mean, abs=0.05)
    assert lateral.std(ddof=1) == pytest.approx(row.lateral_std, rel=0.3)
    assert longitudinal.std(ddof=1) == pytest.approx(row.longitudinal_std, rel=0.3)


def test_drift_follows_the_reach_without_jumping():
    """An arm whose reach wanders across Spot's centre line moves the displaced goal smoothly
    (a sign-of-the-reach model threw it 0.3 m from side to side, and Spot never arrived); one
    reaching well to the right drifts Spot by the report's full bias to the right."""
    controller = BaseController(LIMITS, "seed", np.random.default_rng(3))
    start, goal = SE2(0.0, 0.0, 0.0), SE2(3.0, 0.0, 0.0)
    controller.command_goal(goal, start)
    targets = []
    for step in range(2000):
        reach = 0.02 * math.sin(step / 50.0)  # to the left, then the right, and back
        controller.update(start, 1 / 240, arm_moving=True, arm_reach_y=reach)
        targets.append([controller.target.x, controller.target.y])
    assert np.abs(np.diff(targets, axis=0)).max() < 0.005

    right = BaseController(LIMITS, "seed", np.random.default_rng(3))
    right.command_goal(goal, start)
    for _ in range(2000):
        right.update(start, 1 / 240, arm_moving=True, arm_reach_y=-0.3)
    lateral_bias = right.target.y - controller.target.y
    assert lateral_bias == pytest.approx(MOVING_ARM.lateral_mean, abs=0.08)


def test_the_arm_moving_once_spot_is_there_does_not_make_it_creep():
    """Spot's error builds up on the way; once near where it is headed it stays headed there,
    however the arm moves (a sequential grasp's arm motion used to slide its goal 20 cm)."""
    controller = BaseController(LIMITS, "seed", np.random.default_rng(5))
    start = SE2(0.0, 0.0, 0.0)
    controller.command_goal(SE2(3.0, 0.0, 0.0), start)
    controller.update(start, 1 / 240, arm_moving=False, arm_reach_y=0.0)
    controller.update(controller.target, 1 / 240, arm_moving=False, arm_reach_y=0.0)  # there
    there = controller.target
    for _ in range(2000):
        controller.update(there, 1 / 240, arm_moving=True, arm_reach_y=-0.4)
    assert controller.target == there
