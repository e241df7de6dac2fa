"""Dynamic grasps end to end with the shipped detectors, judged by physics: the bear is metres
away, Spot walks, the bear must rise and stay held."""

from __future__ import annotations

import logging
from pathlib import Path

import pytest

from spotgrasp.config import load_scene
from spotgrasp.inprocess.runs import run_dynamic_grasp
from spotgrasp.record import Recorder
from spotgrasp.sim.base_controller import POSITION_GAIN
from spotgrasp.strategies import STRATEGIES
from spotgrasp.strategies.continuous import CONTINUOUS
from spotgrasp.tasks.perceive import TrainedDetectors
from spotgrasp.verdict import LIFT_SUCCESS

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def grasp(scene_file: str, strategy: str, seed: int | None = None) -> dict:
    """One run of a shipped scene, with its own seed or `seed`."""
    scene = load_scene(CONFIGS / scene_file)
    result = run_dynamic_grasp(
        scene if seed is None else scene.model_copy(update={"seed": seed}),
        strategy=strategy,
        detect=TrainedDetectors(),
        recorder=Recorder.disabled(),
    )
    return result.to_json()


@pytest.mark.slow
@pytest.mark.parametrize("strategy", STRATEGIES)
def test_each_strategy_grasps_the_bear_without_noise(strategy):
    result = grasp("dynamic_exact.yaml", strategy)
    assert result["success"], result
    assert result["lift_height_m"] >= LIFT_SUCCESS
    assert result["grasp_time_s"] > 0
    assert any("walk" in phase for phase in result["phases"])
    # noise none: Spot stops where it was sent, or, grasping on the move, where it was slow
    # enough to go down (its approach slows in proportion to the distance left)
    stop = CONTINUOUS.slow_base / POSITION_GAIN if strategy == "continuous" else 0.0
    assert result["base_error_m"] < 0.02 + stop
    # the judge saw the fingers close on the bear it held, Spot at its true speed then: the
    # stop-and-go strategies close standing
    speed = result["base_speed_at_close_mps"]
    assert speed is not None and speed < (1.0 if strategy == "continuous" else 0.05)


@pytest.mark.slow
def test_with_the_real_robots_error_two_stage_misses_and_continuous_succeeds():
    """The report's failure: Spot misses its goal while the arm moves, and the open-loop hover
    no longer fits; the closed loop absorbs the same miss."""
    two_stage = grasp("regression_two_stage.yaml", "two-stage")
    continuous = grasp("regression_two_stage.yaml", "continuous")
    assert not two_stage["success"], two_stage
    assert two_stage["base_error_m"] > 0.2  # it was sent somewhere and ended far from it
    assert continuous["success"], continuous


@pytest.mark.slow
@pytest.mark.parametrize(
    "scene_file",
    [
        "regression_blocked_arm.yaml",
        "regression_drift_into_bear.yaml",
        "regression_head_axis_flip.yaml",
        "regression_corrective_walk.yaml",
    ],
)
def test_continuous_lifts_where_it_once_failed(scene_file):
    """Bench scenes it failed: the servo's joint-space pull stuck short of the pre-grasp (now a
    planned way round), Spot walking over the bear (now stopped before it), the grasp
    re-chosen at every look as the head's axis flipped (now only when two looks agree), and a
    corrective walk that carried the reaching arm into the bear (now it gazes on the way)."""
    result = grasp(scene_file, "continuous")
    assert result["success"], result


@pytest.mark.slow
def test_a_bear_already_within_reach_is_found_and_lifted():
    """configs/near_teddy.yaml: the bear 0.9 m ahead, under the look pose's view (it sees the
    floor from 1.54 m): the first look turns down to the grasp region, as the static grasp's."""
    result = grasp("near_teddy.yaml", "continuous")
    assert result["success"], result


@pytest.mark.slow
def test_a_bear_not_found_from_the_start_is_found_a_step_ahead_and_lifted():
    """configs/regression_search_step.yaml: on a floor no detector was trained on, the wrist
    camera finds no bear 3.7 m away from Spot's start; Spot steps ahead, looks again and lifts
    it, the grasp timed from the first detection."""
    result = grasp("regression_search_step.yaml", "continuous")
    assert result["phases"]["search"] > 0.0, result
    assert result["success"], result


@pytest.mark.slow
def test_a_walk_held_near_its_goal_ends_there_and_the_sequential_grasp_lifts():
    """configs/regression_held_walk.yaml: Spot's avoidance holds it 7 cm off the sequential
    strategy's goal beside a box; the walk ends where it stands (it once timed out after 30 s
    there, `base_timeout`) and the grasp is planned from there."""
    result = grasp("regression_held_walk.yaml", "sequential")
    assert result["success"], result
    assert result["phases"]["walk"] < 10.0, result


@pytest.mark.slow
def test_the_same_seed_replays_a_stalled_servo_to_the_same_grasp_time(caplog):
    """Compute charged on the simulated clock, sway on, IK and OMPL seeded from the scene's seed
    (test_motion replays OMPL's own search): a scene whose continuous servo stalls and follows
    an OMPL plan ends alike twice, to the grasp time. Since every search is charged for its
    work, no shipped scene stalls with its own seed; configs/regression_blocked_arm.yaml with
    seed 7 does (15.05 s; seeds 1-8 of it and of box_on_the_way.yaml were tried)."""
    with caplog.at_level(logging.INFO, logger="spotgrasp.strategies.continuous"):
        first = grasp("regression_blocked_arm.yaml", "continuous", seed=7)
    assert "following a planned way" in caplog.text  # the scene still stalls into a search
    again = grasp("regression_blocked_arm.yaml", "continuous", seed=7)
    assert first["success"], first
    assert first["compute_profile"] == "onboard"
    assert first == again
