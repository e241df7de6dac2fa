"""Pose's plain-float quaternion maths gives scipy Rotation's numbers, float for float: the
speed-up (issue 25) must not move a trial's outcome by a bit."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from spotgrasp.geometry import SE2, Pose, conjugate, rotate, rotation_matrix, yaw_quaternion

CASES = 200


def _poses(rng: np.random.Generator) -> tuple[Pose, Pose]:
    return tuple(Pose(rng.normal(size=3), rng.normal(size=4)) for _ in range(2))


@pytest.mark.parametrize("count", [1, 2, 500])
def test_pose_maths_is_scipys_float_for_float(count):
    rng = np.random.default_rng(count)
    for _ in range(CASES):
        a, b = _poses(rng)
        points = rng.normal(size=(count, 3))
        ra, rb = Rotation.from_quat(a.quaternion), Rotation.from_quat(b.quaternion)
        composed = a @ b
        np.testing.assert_array_equal(composed.position, a.position + ra.apply(b.position))
        np.testing.assert_array_equal(
            composed.quaternion, Pose(b.position, (ra * rb).as_quat()).quaternion
        )
        inverse = a.inverse()
        np.testing.assert_array_equal(inverse.position, -ra.inv().apply(a.position))
        np.testing.assert_array_equal(
            inverse.quaternion, Pose(a.position, ra.inv().as_quat()).quaternion
        )
        np.testing.assert_array_equal(a.matrix[:3, :3], ra.as_matrix())
        np.testing.assert_array_equal(a.apply(points), ra.apply(points) + a.position)
        np.testing.assert_array_equal(a.apply(points[0]), ra.apply(points[0]) + a.position)


def test_inverse_undoes_the_pose():
    a, _ = _poses(np.random.default_rng(0))
    np.testing.assert_allclose((a @ a.inverse()).matrix, np.eye(4), atol=1e-12)


def test_yaw_turns_are_scipys_float_for_float():
    for yaw in np.random.default_rng(1).uniform(-7.0, 7.0, CASES):
        turn = Rotation.from_euler("z", yaw)
        np.testing.assert_array_equal(yaw_quaternion(yaw), turn.as_quat())
        points = np.random.default_rng(2).normal(size=(50, 3))
        np.testing.assert_array_equal(
            rotate(rotation_matrix(conjugate(yaw_quaternion(yaw))), points),
            turn.inv().apply(points),
        )
        np.testing.assert_array_equal(
            SE2(1.0, 2.0, yaw).to_pose(0.5).quaternion, Pose(np.zeros(3), turn.as_quat()).quaternion
        )
