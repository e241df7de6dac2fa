"""The stationary grasp end to end, judged by physics: the bear rises and stays held.

Perception here is tests/mask_perceiver.py, which reads ground-truth segmentation masks as a
labelled stand-in for the detector (issue 3) and localiser (issue 4); the grasp, planning and
physics are the real ones.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from mask_perceiver import mask_perceiver
from spotgrasp.config import load_scene
from spotgrasp.inprocess.runs import plan_scene, run_static_grasp
from spotgrasp.record import Recorder
from spotgrasp.verdict import HOLD_SUCCESS, LIFT_SUCCESS

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


@pytest.mark.slow
def test_grasp_static_lifts_the_bear_in_near_teddy():
    result = run_static_grasp(
        load_scene(CONFIGS / "near_teddy.yaml"),
        perceiver=mask_perceiver,
        recorder=Recorder.disabled(),
    )
    assert result.success, result
    assert result.failure is None
    assert result.lift_height_m >= LIFT_SUCCESS
    data = result.to_json()
    assert set(data) >= {"success", "strategy", "grasp_time_s", "lift_height_m", "failure"}
    assert data["judge"]["held_s"] >= HOLD_SUCCESS, "the world saw it held by the hand alone"


@pytest.mark.slow
# then: beside Spot's front left leg, out of the front cameras' view (the wrist looks aside); in
# front of its nose, too near for the front cameras' depth (the wrist looks down, close); beside
# its front right leg, level with the hips (the wrist looks far aside)
@pytest.mark.parametrize(
    "x, y, yaw",
    [(0.85, -0.25, 1.6), (0.8, 0.3, 2.6), (0.6, 0.6, 0.4), (0.6, 0.0, -1.26), (0.3, -0.6, 1.97)],
)
def test_grasp_static_lifts_the_bear_at_other_placements(make_scene, x, y, yaw):
    scene = make_scene([{"name": "bear", "class": "teddy_bear", "x": x, "y": y, "yaw": yaw}])
    result = run_static_grasp(scene, perceiver=mask_perceiver, recorder=Recorder.disabled())
    assert result.success, result


def test_unreachable_bear_fails_cleanly(make_scene):
    scene = make_scene([{"name": "bear", "class": "teddy_bear", "x": 1.6, "y": -0.5}])
    result = run_static_grasp(scene, perceiver=mask_perceiver, recorder=Recorder.disabled())
    assert not result.success
    assert result.failure == "unreachable"


def test_unseen_bear_fails_as_not_detected_after_looking_around(make_scene):
    scene = make_scene([{"name": "bear", "class": "teddy_bear", "x": -2.0, "y": 0.0}])
    result = run_static_grasp(scene, perceiver=mask_perceiver, recorder=Recorder.disabled())
    assert not result.success and result.failure == "not_detected"
    assert result.attempts == 1  # every look-around pose tried, no grasp


def test_plan_gives_a_base_goal_when_out_of_reach(make_scene):
    scene = make_scene([{"name": "bear", "class": "teddy_bear", "x": 1.6, "y": -0.5}])
    result = plan_scene(scene, perceiver=mask_perceiver, recorder=Recorder.disabled())
    assert result["success"], result
    assert result["base_goal"]["x"] > 0.3  # Spot must walk towards it
    assert result["arm_path_joints"] > 2
