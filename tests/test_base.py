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
    ErrorRow,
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


@pytest.mark.slow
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


DT = 1 / 60  # s: coarser than the simulator's 1/240 s step, so that 400 walks take seconds


def drive(
    controller: BaseController,
    pose: SE2,
    seconds: float,
    *,
    reach: float | None = None,
    until_still: bool = False,
):
    """Step the pure-numpy controller, integrating its body-frame velocity as the simulator does;
    `reach` (the tool's body-frame y) keeps the arm moving. Returns the pose and its velocity."""
    velocity = np.zeros(3)
    for step in range(int(round(seconds / DT))):
        velocity = controller.update(
            pose, DT, arm_moving=reach is not None, arm_reach_y=reach or 0.0
        )
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        pose = SE2(
            pose.x + (c * velocity[0] - s * velocity[1]) * DT,
            pose.y + (s * velocity[0] + c * velocity[1]) * DT,
            pose.yaw + velocity[2] * DT,
        )
        if until_still and step > 10 and np.abs(velocity).max() < 1e-4:
            break
    return pose, velocity


def ordered_walk(kind: str, length: float, seed: int, reach: float | None) -> SE2:
    """One walk of `length` m straight ahead from the origin, ordered as a goal or as 1 m/s
    for length / 1 m/s (the slew ramps cancel out: a perfect Spot stops `length` ahead)."""
    controller = BaseController(LIMITS, "seed", np.random.default_rng(seed))
    start = SE2(0.0, 0.0, 0.0)
    if kind == "goal":
        controller.command_goal(SE2(length, 0.0, 0.0), start)
    else:
        controller.command_velocity((1.0, 0.0, 0.0), length / 1.0, start)
    end, _ = drive(controller, start, length + 4.0, reach=reach, until_still=True)
    return end


@pytest.mark.parametrize(
    ("reach", "row"), [(None, STILL_ARM), (-0.2, MOVING_ARM)], ids=["still", "arm_right"]
)
def test_velocity_and_goal_walks_of_one_length_miss_alike(reach, row: ErrorRow):
    """No way of ordering a walk escapes Table 5.4: 100 walks ordered as velocities and 100
    ordered as goals, of the same lengths (1.5-4 m) and the same draws, end with means within
    5 cm and spreads within 30% of each other and of the table (the old controller dropped a
    velocity walk's error: it stopped exactly)."""
    lengths = np.random.default_rng(0).uniform(1.5, 4.0, 100)
    errors = {}
    for kind in ("goal", "velocity"):
        ends = [ordered_walk(kind, length, i, reach) for i, length in enumerate(lengths)]
        errors[kind] = np.array(
            [(end.y, end.x - length) for end, length in zip(ends, lengths, strict=True)]
        )
    goal, velocity = errors["goal"], errors["velocity"]
    assert np.abs(goal.mean(axis=0) - velocity.mean(axis=0)).max() < 0.05
    ratio = velocity.std(axis=0, ddof=1) / goal.std(axis=0, ddof=1)
    assert np.all(np.abs(ratio - 1.0) < 0.3)
    for walks in (goal, velocity):
        assert walks[:, 0].mean() == pytest.approx(row.lateral_mean, abs=0.05)
        assert walks[:, 1].mean() == pytest.approx(row.longitudinal_mean, abs=0.05)
        assert walks[:, 0].std(ddof=1) == pytest.approx(row.lateral_std, rel=0.3)
        assert walks[:, 1].std(ddof=1) == pytest.approx(row.longitudinal_std, rel=0.3)


def stop_errors(noise: str, walks: int) -> np.ndarray:
    """Walks ordered as 3 m goals, stopped at full speed halfway: where Spot ends, relative to
    where braking at its limit from the moment of the stop would have put it (lateral, along)."""
    errors = []
    for seed in range(walks):
        controller = BaseController(LIMITS, noise, np.random.default_rng(seed))
        start = SE2(0.0, 0.0, 0.0)
        controller.command_goal(SE2(3.0, 0.0, 0.0), start)
        pose, velocity = drive(controller, start, 1.6)  # about halfway, near 1 m/s
        controller.stop(pose)
        braking = float(velocity[:2] @ velocity[:2]) / (2.0 * LIMITS.linear_accel)
        heading = math.atan2(velocity[1], velocity[0]) + pose.yaw
        exact = SE2(pose.x + braking * math.cos(heading), pose.y + braking * math.sin(heading), 0)
        end, _ = drive(controller, pose, 4.0, until_still=True)
        local = SE2(end.x, end.y, 0.0).relative_to(SE2(exact.x, exact.y, heading))
        errors.append((local.y, local.x))
    return np.array(errors)


def test_a_stop_from_speed_carries_what_the_walk_had_left_of_its_error():
    """Stopped halfway, Spot does not brake exactly: the half of the walk's error it had not yet
    shown comes out as it comes to stand (about half Table 5.4's spread, here 1.6 m walked
    so the full length share); without tracking noise the stop is exact."""
    noisy = stop_errors("seed", 60)
    assert noisy[:, 1].std(ddof=1) > 0.3 * STILL_ARM.longitudinal_std
    assert noisy[:, 0].std(ddof=1) > 0.3 * STILL_ARM.lateral_std
    assert np.abs(stop_errors("none", 3)).max() < 0.01  # braking in 1/60 s steps: 8 mm short
