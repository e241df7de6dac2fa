"""IK, the planning scene and OMPL planning: paths respect limits, avoid obstacles and the floor,
and hold up when re-checked ten times finer than the planner checked them."""

from __future__ import annotations

import numpy as np
import pytest

from spotgrasp.geometry import SE2
from spotgrasp.planning import ik, motion, pace
from spotgrasp.sim.kinematics import load_arm_chain
from spotgrasp.sim.planning_scene import FLOOR_CLEARANCE, PlanningScene
from spotgrasp.sim.robot import LOOK_POSE, TOOL_LINK, JointLimits
from spotgrasp.sim.world import World

FINE = 0.002  # rad: ten times finer than motion.RESOLUTION
LOOK = np.array(LOOK_POSE)
# An arm stretched forward and low, its tool ~0.9 m ahead of Spot's centre
FORWARD_LOW = np.array([0.0, 1.2, np.pi, 1.4, 0.0, 1.0, np.pi / 2])


@pytest.fixture(scope="module")
def chain():
    return load_arm_chain()


@pytest.fixture(scope="module")
def scene():
    with PlanningScene() as s:
        s.set_base(SE2(0.0, 0.0, 0.0))
        yield s


@pytest.fixture(scope="module")
def limits(make_scene) -> ik.Limits:
    with World(make_scene(), settle=False) as world:
        joint_limits: JointLimits = world.robot.arm_limits
    return ik.planning_limits(joint_limits)


def test_chain_forward_kinematics_matches_pybullet(chain, scene):
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(-2.0, 2.0, 7)
        scene.set_arm(q)
        expected = scene.link_position(TOOL_LINK) - [0.0, 0.0, chain.body_height]
        np.testing.assert_allclose(ik.forward(chain, q)[:3, 3], expected, atol=1e-6)


def test_ik_reaches_a_pose_within_limits_and_collision_free(chain, scene, limits):
    target = ik.forward(chain, FORWARD_LOW)
    free = scene.collision_fn()
    solutions = ik.solve(
        chain,
        target,
        limits=limits,
        is_valid=free,
        seeds=[LOOK],
        rng=np.random.default_rng(0),
        reference=LOOK,
    )
    assert solutions
    for q in solutions:
        assert np.all(q >= limits.lower) and np.all(q <= limits.upper)
        assert free(q)
        np.testing.assert_allclose(ik.forward(chain, q)[:3, 3], target[:3, 3], atol=2e-3)


def _fine_checks(path: np.ndarray, scene: PlanningScene, limits: ik.Limits) -> None:
    free = scene.collision_fn()
    assert motion.path_valid(path, free, FINE)
    assert np.all(path >= limits.lower - 1e-9) and np.all(path <= limits.upper + 1e-9)
    for a, b in zip(path[:-1], path[1:], strict=True):
        for s in np.linspace(0, 1, 20):
            scene.set_arm(a + s * (b - a))
            for link in ("bracelet_link", "left_finger_link", "right_finger_link"):
                assert scene.link_position(link)[2] > FLOOR_CLEARANCE  # never through the floor


def test_plan_goes_around_an_obstacle(scene, limits):
    # a box where the wrist passes halfway along the direct joint-space move
    scene.set_arm((LOOK + FORWARD_LOW) / 2)
    wrist = scene.link_position("spherical_wrist_2_link")
    scene.set_object(centre=wrist, half_extents=np.full(3, 0.05), yaw=0.0, padding=0.02)
    free = scene.collision_fn()
    try:
        assert free(LOOK) and free(FORWARD_LOW)
        assert not motion.segment_valid(LOOK, FORWARD_LOW, free, FINE)
        path = motion.plan(LOOK, FORWARD_LOW, free, limits, seed=1)
        assert path is not None and path.planner == "RRTConnect"
        assert len(path.waypoints) > 2
        _fine_checks(path.waypoints, scene, limits)
    finally:
        scene.clear_object()


def test_a_seed_replays_the_same_path_and_budget_bounds_the_search(scene, limits):
    """Seeded and bounded by checked states, not wall time: one seed, one path, on any load;
    another seed, another path; a budget too small to find one gives none."""
    scene.set_arm((LOOK + FORWARD_LOW) / 2)
    wrist = scene.link_position("spherical_wrist_2_link")
    scene.set_object(centre=wrist, half_extents=np.full(3, 0.05), yaw=0.0, padding=0.02)
    free = scene.collision_fn()
    try:
        first, again, other = (
            motion.plan(LOOK, FORWARD_LOW, free, limits, seed=s) for s in (7, 7, 8)
        )
        assert first is not None and again is not None and other is not None
        np.testing.assert_array_equal(first.waypoints, again.waypoints)
        assert first.checks == again.checks <= motion.MAX_CHECKS
        assert not np.array_equal(first.waypoints, other.waypoints)
        assert motion.plan(LOOK, FORWARD_LOW, free, limits, seed=7, max_checks=50) is None
    finally:
        scene.clear_object()


def test_random_plans_are_valid_when_rechecked_finely(chain, scene, limits):
    free = scene.collision_fn()
    rng = np.random.default_rng(3)
    planned = 0
    while planned < 8:
        goal = rng.uniform(limits.lower / 2, limits.upper / 2)
        if not free(goal):
            continue
        path = motion.plan(LOOK, goal, free, limits, seed=planned + 1)
        assert path is not None
        _fine_checks(path.waypoints, scene, limits)
        planned += 1


def test_time_parametrisation_keeps_velocity_and_acceleration_limits(limits):
    waypoints = np.stack([LOOK, FORWARD_LOW, np.zeros(7)])
    trajectory = motion.time_parametrise(waypoints, limits)
    dt = np.diff(trajectory.times)
    velocity = np.diff(trajectory.positions, axis=0) / dt[:, None]
    assert np.all(np.abs(velocity) <= limits.velocity * (1 + 1e-6))
    acceleration = np.diff(velocity, axis=0) / dt[1:, None]
    # finite differences of a trapezoid overshoot its acceleration only at the ramp corners
    assert np.percentile(np.abs(acceleration) / limits.acceleration, 95) <= 1.0 + 1e-6
    np.testing.assert_allclose(trajectory.positions[-1], np.zeros(7))
    np.testing.assert_allclose(trajectory.positions[0], LOOK)


def test_a_straight_tool_line_moves_at_the_shared_tool_speed(chain, scene, limits):
    """Every strategy goes down at pace.DESCEND_SPEED: the sequential grasp's timed approach
    covers its line in length / speed (the continuous one servos along it as fast)."""
    start = ik.forward(chain, FORWARD_LOW)
    below = start.copy()
    below[2, 3] -= 0.10
    line = ik.straight_line(chain, FORWARD_LOW, below, limits, scene.collision_fn())
    assert line is not None
    trajectory = motion.time_parametrise_line(
        line, limits, length=0.10, tool_speed=pace.DESCEND_SPEED
    )
    assert trajectory.duration == pytest.approx(0.10 / pace.DESCEND_SPEED, rel=1e-6)
    tool = np.array([ik.forward(chain, q)[:3, 3] for q in trajectory.positions])
    speed = np.linalg.norm(np.diff(tool, axis=0), axis=1) / np.diff(trajectory.times)
    np.testing.assert_allclose(speed, pace.DESCEND_SPEED, rtol=0.05)
    np.testing.assert_allclose(tool[-1], below[:3, 3], atol=2e-3)
    velocity = np.diff(trajectory.positions, axis=0) / np.diff(trajectory.times)[:, None]
    assert np.all(np.abs(velocity) <= limits.velocity * (1 + 1e-6))


def test_unknown_planner_name_is_an_error(scene, limits):
    scene.set_arm((LOOK + FORWARD_LOW) / 2)
    wrist = scene.link_position("spherical_wrist_2_link")
    scene.set_object(centre=wrist, half_extents=np.full(3, 0.05), yaw=0.0, padding=0.02)
    try:
        with pytest.raises(KeyError):
            motion.plan(LOOK, FORWARD_LOW, scene.collision_fn(), limits, seed=1, planner="nope")
    finally:
        scene.clear_object()
