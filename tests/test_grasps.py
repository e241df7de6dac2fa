"""Grasp candidates from depth points: the closing axis across the top part's narrow side."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from spotgrasp.planning.grasps import GRASP_DEPTH, ObjectEstimate, pose_aware_candidates

# The bear's depth points as the continuous grasp saw them at its first closing in two benchmark
# scenes (`spotgrasp bench --seed 0`, scenes 58 and 117; 1500 points per camera): the wrist camera
# from close above and one front camera, each registered to the other to a cm or two. Stacked,
# the two views put the closing axis 90 and 80 deg off the head's narrow side, and all three
# closings of both runs missed.
VIEWS = Path(__file__).parent / "data" / "two_view_heads.npz"


@pytest.mark.parametrize("scene", ["scene58", "scene117"])
def test_closing_axis_is_across_the_heads_narrow_side_from_two_views(scene):
    data = np.load(VIEWS)
    views = tuple(data[k].astype(float) for k in data.files if k.startswith(f"{scene}_spot"))
    views = (data[f"{scene}_wrist"].astype(float), *views)
    estimate = ObjectEstimate(data[f"{scene}_centre"].astype(float), np.eye(3) * 1e-4, views)
    pose = pose_aware_candidates(estimate, robot_xy=np.zeros(2))[0].pose
    closing = np.arctan2(pose.matrix[1, 0], pose.matrix[0, 0])
    narrow = float(data[f"{scene}_yaw"]) + np.pi / 2  # the head is deep along the bear's y
    error = np.angle(np.exp(2j * (closing - narrow))) / 2
    assert abs(np.degrees(error)) < 15.0


def test_the_grasp_height_follows_the_fused_centre_not_a_thinned_top():
    """A bear 0.28 m tall (centre 0.14 m up) whose latest views lost the top 2 cm of the head to
    grazing-angle holes: the pads still go GRASP_DEPTH below its real top."""
    rng = np.random.default_rng(0)
    points = rng.uniform([-0.05, -0.07, 0.0], [0.05, 0.07, 0.26], size=(400, 3))
    estimate = ObjectEstimate(np.array([0.0, 0.0, 0.14]), np.eye(3) * 1e-4, (points,))
    pose = pose_aware_candidates(estimate, robot_xy=np.array([-1.0, 0.0]))[0].pose
    assert pose.position[2] == pytest.approx(0.28 - GRASP_DEPTH, abs=1e-6)
