"""Grasps among other objects, end to end with the shipped detectors: the bear is lifted and
nothing else is pushed (the judge fails a run that moved another object > 5 cm), and Spot walks
round a box on its way rather than through it."""

from __future__ import annotations

from pathlib import Path

import pytest

from spotgrasp.config import load_scene
from spotgrasp.inprocess.runs import run_dynamic_grasp, run_static_grasp
from spotgrasp.record import Recorder
from spotgrasp.tasks.perceive import DetectingPerceiver, TrainedDetectors
from spotgrasp.verdict import DISTURBED, LIFT_SUCCESS

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
UNTOUCHED = 0.005  # m: a box Spot's legs touched moves more than this


def test_a_stationary_grasp_beside_a_box_lifts_the_bear_and_leaves_the_box():
    scene = load_scene(CONFIGS / "box_beside_bear_static.yaml")
    recorder = Recorder.disabled()
    perceiver = DetectingPerceiver(TrainedDetectors(), recorder=recorder)
    result = run_static_grasp(scene, perceiver=perceiver, recorder=recorder).to_json()
    assert result["success"], result
    assert result["lift_height_m"] >= LIFT_SUCCESS
    assert result["moved_m"]["box1"] <= DISTURBED


@pytest.mark.slow
@pytest.mark.parametrize(
    "scene_file, moved",
    [("box_beside_bear.yaml", DISTURBED), ("box_on_the_way.yaml", UNTOUCHED)],
)
def test_a_continuous_grasp_among_boxes_lifts_the_bear_and_leaves_the_box(scene_file, moved):
    result = run_dynamic_grasp(
        load_scene(CONFIGS / scene_file),
        strategy="continuous",
        detect=TrainedDetectors(),
        recorder=Recorder.disabled(),
    ).to_json()
    assert result["success"], result
    assert result["lift_height_m"] >= LIFT_SUCCESS
    assert result["moved_m"]["box1"] <= moved


@pytest.mark.slow
@pytest.mark.parametrize("strategy", ["continuous", "sequential"])
def test_spot_walks_round_a_box_on_its_way_that_no_detector_names(strategy):
    """configs/box_on_the_way.yaml with a detector blind to boxes (as the wrist detector is to
    the blue box on the wide family's blue floor): the box stands out of the wrist camera's
    depth, so Spot walks round it, for the strategy that looks as it walks and for the one that
    looks once, then walks."""
    detectors = TrainedDetectors()

    def blind_to_boxes(frame, *, search=False):
        return [d for d in detectors(frame, search=search) if d.label != "box"]

    result = run_dynamic_grasp(
        load_scene(CONFIGS / "box_on_the_way.yaml"),
        strategy=strategy,
        detect=blind_to_boxes,
        recorder=Recorder.disabled(),
    ).to_json()
    assert result["success"], result
    assert result["moved_m"]["box1"] <= UNTOUCHED
