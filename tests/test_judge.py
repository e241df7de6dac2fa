"""The world's judge decides success from physics, outside every strategy (DESIGN §6): a
strategy that claims a lift it never made fails, a target lifted by anything but the gripper is
not held, a lift with another object pushed fails as that push, and a hold the strategy left
undecided is watched on until it is decided."""

from __future__ import annotations

from dataclasses import replace

import pytest

from spotgrasp.inprocess.runs import simulated
from spotgrasp.record import Recorder
from spotgrasp.sim.world import World
from spotgrasp.strategies import drive
from spotgrasp.strategies.session import DynamicGraspResult
from spotgrasp.tasks.outcome import judged
from spotgrasp.tasks.perceive import TrainedDetectors
from spotgrasp.verdict import DISTURBED, HOLD_SUCCESS, LIFT_SUCCESS, Verdict

LIFTED = Verdict(lift_m=0.2, held_s=1.5, holding=False)


def drive_continuous(scene, runner, monkeypatch, judge=None) -> dict:
    """`runner` run as the continuous strategy in `scene`, judged by `judge` (the world's own
    judge by default): the grasp's JSON."""
    monkeypatch.setitem(drive.RUNNERS, "continuous", runner)
    recorder = Recorder.disabled()
    with simulated(scene, recorder) as (world, robot, run_log):
        return drive.drive_dynamic_grasp(
            robot,
            scene=scene,
            judge=judge or world,
            run_log=run_log,
            strategy="continuous",
            detect=TrainedDetectors(),
            recorder=recorder,
        ).to_json()


def test_a_strategy_that_claims_a_lift_it_never_made_fails(make_scene, monkeypatch):
    def claims_success(session):
        return session.finish(None, grasp_time=1.0)

    result = drive_continuous(make_scene(), claims_success, monkeypatch)
    assert not result["success"]
    assert result["failure"] == "grasp_missed"
    assert result["grasp_time_s"] is None
    assert result["judge"] == {
        "lift_m": 0.0,
        "held_s": 0.0,
        "moved_m": {},
        "base_speed_at_close_mps": None,  # no fingers closed on a lift
    }
    assert result["base_speed_at_close_mps"] is None


def test_a_bear_lifted_by_anything_but_the_gripper_is_not_held(make_scene):
    """The bear set on a box 0.22 m tall: its lowest point is well above the floor it rested
    on, but the box holds it, not the gripper."""
    scene = make_scene(
        [
            {"name": "bear", "class": "teddy_bear", "x": 3.0, "y": 0.0},
            {"name": "box1", "class": "box", "x": 3.0, "y": -0.6, "scale": 2.5},
        ]
    )
    with World(scene) as world:
        client, bear = world.sim.client, world.objects["bear"]
        position, orientation = client.getBasePositionAndOrientation(bear)
        rise = client.getAABB(world.objects["box1"])[1][2] - client.getAABB(bear)[0][2]
        client.resetBasePositionAndOrientation(
            bear, [3.0, -0.6, position[2] + rise + 0.005], orientation
        )
        world.run(2 * HOLD_SUCCESS)
        verdict = world.verdict()
    assert verdict.lift_m > 2 * LIFT_SUCCESS
    assert verdict.held_s < 0.1, "held only while it fell the last 5 mm onto the box"
    assert not verdict.success
    assert verdict.failure(None) == "grasp_slipped"


def test_a_lift_that_pushed_another_object_6_cm_fails_as_that_push():
    pushed = replace(LIFTED, moved_m={"box1": DISTURBED + 0.01, "mug1": 0.01})
    assert replace(LIFTED, moved_m={"box1": 0.01}).success
    assert not pushed.success
    assert pushed.failure(None) == "disturbed_box1"
    assert pushed.failure("unreachable") == "unreachable", "a failed run keeps its reason"


def test_a_strategy_that_gives_up_holding_the_bear_is_timed_to_the_runs_end(
    make_scene, monkeypatch
):
    """Success is the judge's whatever the strategy claimed: a strategy that gave up with the
    bear in its hand (seed 20261225, scene 109: two-stage's gripper carried it up 0.70 m) is
    scored a success, timed from the first detection to the run's end."""

    def gives_up(session):
        session.first_seen = session.robot.time
        session.executor.wait(2.0)
        return session.finish("grasp_missed")

    result = drive_continuous(make_scene(), gives_up, monkeypatch, judge=Held())
    assert result["success"] and result["failure"] is None
    assert result["grasp_time_s"] == pytest.approx(2.0, abs=0.01)


class Held:
    """A judge that has seen the target held long enough."""

    def verdict(self) -> Verdict:
        return replace(LIFTED, holding=True)


class Holding:
    """A judge whose target is held, from 0.4 s into its hold, for as long as it is stepped."""

    def __init__(self):
        self.held = 0.4

    def step(self) -> None:
        self.held += 0.1

    def verdict(self) -> Verdict:
        return Verdict(0.2, self.held, holding=True)


@pytest.mark.parametrize("claimed", [None, "grasp_slipped"])
def test_a_hold_left_undecided_is_watched_until_it_is_decided(claimed):
    """The strategy stopped 0.4 s into the hold: physics runs on until the judge has seen
    the 1 s, and success is the judge's whatever the strategy claimed."""
    judge = Holding()
    claim = DynamicGraspResult(
        success=claimed is None,
        strategy="continuous",
        failure=claimed,
        grasp_time_s=5.0,
        phases={},
        base_goal=None,
        base_error_m=None,
        attempts=1,
        generator="pose_aware",
        compute_profile="onboard",
        compute_scale=1.0,
    )
    result = judged(claim, judge, judge.step)
    assert judge.held == pytest.approx(HOLD_SUCCESS)
    assert result.success and result.failure is None
    assert result.grasp_time_s == 5.0
    assert result.lift_height_m == 0.2
    assert result.judge.held_s == pytest.approx(HOLD_SUCCESS)
