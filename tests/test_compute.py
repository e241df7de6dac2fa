"""Compute on the simulated clock (tasks/compute.py): a result is usable only after its latency,
commands arrive after theirs, physics runs on meanwhile, `none` charges nothing, and a search
pays for the work it did, every search of a run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from spotgrasp.config import load_scene
from spotgrasp.geometry import SE2
from spotgrasp.inprocess.run_logger import RunLogger
from spotgrasp.inprocess.runs import run_dynamic_grasp
from spotgrasp.perception.detection.oracle import oracle_detector
from spotgrasp.perception.localisation.fusion import ObjectTrack
from spotgrasp.planning import ik
from spotgrasp.planning.grasp_plan import GraspPlanner
from spotgrasp.planning.grasps import ObjectEstimate
from spotgrasp.planning.work import Work
from spotgrasp.record import Recorder
from spotgrasp.sim.kinematics import load_arm_chain
from spotgrasp.sim.robot import LOOK_POSE
from spotgrasp.sim.simulated import SimulatedRobot
from spotgrasp.sim.world import World
from spotgrasp.strategies import STRATEGIES
from spotgrasp.strategies.continuous import ContinuousGrasp
from spotgrasp.strategies.session import Session
from spotgrasp.tasks.compute import ONBOARD, ComputeClock
from spotgrasp.tasks.execution import Executor
from spotgrasp.tasks.perceive import DetectingPerceiver, TrainedDetectors

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
WRIST_LOOK = ONBOARD.detection + ONBOARD.localisation + ONBOARD.hop  # one frame, one pass


def _scene(make_scene, profile: str, scale: float = 1.0, x: float = 3.0):
    bear = [{"name": "bear", "class": "teddy_bear", "x": x, "y": 0.0}]
    return make_scene(bear, compute={"profile": profile, "scale": scale})


def _bear_estimate(x: float) -> ObjectEstimate:
    """A bear estimated `x` m ahead of Spot's centre: depth points filling a 0.10 x 0.14 m
    body 0.26 m tall, its centre known to 1 cm."""
    points = np.random.default_rng(0).uniform([-0.05, -0.07, 0.0], [0.05, 0.07, 0.26], (400, 3))
    centre = np.array([x, 0.0, 0.13])
    return ObjectEstimate(centre, np.eye(3) * 1e-4, (points + [x, 0.0, 0.0],))


def _executor(world: World) -> Executor:
    return Executor(
        SimulatedRobot(world), world.scene.compute, RunLogger(world, Recorder.disabled())
    )


def _wrist(world: World, executor: Executor) -> DetectingPerceiver:
    return DetectingPerceiver(
        oracle_detector(world),
        recorder=Recorder.disabled(),
        cameras=("wrist",),
        masks=True,
        executor=executor,
    )


def test_a_look_is_usable_no_earlier_than_its_frames_time_plus_latency(make_scene):
    with World(_scene(make_scene, "onboard")) as world:
        executor = _executor(world)
        perceiver, track = _wrist(world, executor), ObjectTrack("teddy_bear")
        exposed = world.time
        look = perceiver.expose(executor.robot, track)
        assert look.exposed_at == exposed and look.seen and look.measurements
        assert all(m.time == exposed for m in look.measurements)  # dated by the exposure
        assert look.ready_at - exposed == pytest.approx(WRIST_LOOK)
        exposed = world.time
        assert perceiver.observe(executor.robot, track) and track.initialised
        assert world.time >= exposed + WRIST_LOOK  # the stop-and-go look waited for it


def test_commands_arrive_after_their_latency_in_order(make_scene):
    with World(_scene(make_scene, "onboard")) as world:
        executor = _executor(world)
        arrived: list[tuple[str, float]] = []
        sent = world.time
        executor.send("spot", lambda: arrived.append(("goal", world.time)))
        executor.send("spot", lambda: arrived.append(("stop", world.time)))
        executor.send("arm", lambda: arrived.append(("arm", world.time)), after=0.02)
        while executor.in_flight("spot") or executor.in_flight("arm"):
            executor.step()
        times = dict(arrived)
        assert [name for name, _ in arrived] == ["arm", "goal", "stop"]
        assert times["goal"] >= sent + ONBOARD.spot_command
        assert times["arm"] >= sent + 0.02 + ONBOARD.arm_command


def test_profile_none_charges_nothing_and_scale_multiplies(make_scene):
    work = Work(ik_iterations=1000, collision_checks=2000)
    with World(_scene(make_scene, "none")) as world:
        executor = _executor(world)
        compute = executor.compute
        assert compute.cost("servo_ik", wall=5.0) == 0.0
        assert compute.search(work, wall=5.0) == 0.0
        assert compute.command("spot") == compute.command("arm") == 0.0
        look = _wrist(world, executor).expose(executor.robot, ObjectTrack("teddy_bear"))
        assert look.ready_at == look.exposed_at
        arrived = []
        executor.send("spot", lambda: arrived.append(world.time))
        assert arrived == [world.time]  # applied at once, before the next step
    with World(_scene(make_scene, "onboard", scale=2.0), settle=False) as world:
        compute = _executor(world).compute
        assert compute.cost("servo_ik", wall=5.0) == pytest.approx(2 * ONBOARD.servo_ik)
        assert compute.search(work, wall=0.0) == pytest.approx(
            2 * (1000 * ONBOARD.ik_iteration + 2000 * ONBOARD.collision_check)
        )
    with World(_scene(make_scene, "measured"), settle=False) as world:
        assert _executor(world).compute.search(work, wall=0.3) == 0.3


def test_a_grasp_search_that_finds_nothing_pays_for_all_it_tried(make_scene, monkeypatch):
    """The same planner searches for a grasp of a bear in easy reach and of one just past it
    (1.05 m ahead: inside the shoulder's nominal reach, so every candidate's IK is tried from
    every seed, and none converges):
    the clock charges each its IK iterations and collision checks, so the failed search costs
    many times the one that succeeds at once (the flat 200 ms of before charged both alike)."""
    compute = ComputeClock(_scene(make_scene, "onboard").compute)
    charged = _charged_work(monkeypatch)
    costs = {}
    with World(_scene(make_scene, "onboard"), settle=False) as world:
        limits = ik.planning_limits(world.robot.arm_limits)
    planner = GraspPlanner(load_arm_chain(), limits)
    try:
        for name, x in (("in reach", 0.75), ("past reach", 1.05)):
            estimate = _bear_estimate(x)
            found, seconds = compute.run_search(
                planner.work,
                lambda estimate=estimate: planner.feasible(
                    estimate, base=SE2(0.0, 0.0, 0.0), q_now=np.asarray(LOOK_POSE)
                )[1],
            )
            costs[name] = (bool(found), seconds)
    finally:
        planner.close()
    assert costs["in reach"][0] and not costs["past reach"][0]
    assert costs["past reach"][1] > 5 * costs["in reach"][1] > 0.0
    assert charged == planner.work, "every unit tallied was charged"


def test_walking_the_loop_uses_each_look_only_after_its_latency(make_scene):
    """Spot walks at its cruising speed; every look the closed loop fuses is of frames exposed
    at least a look's latency earlier, Spot walked on meanwhile, and the estimate stays where
    the bear is (each frame localised from the camera pose at its exposure: with the pose at
    use, a 0.26 s look at 1 m/s would put the bear 26 cm off)."""
    scale = 3.0
    latency = scale * WRIST_LOOK  # the least a look costs: the wrist camera alone
    with World(_scene(make_scene, "onboard", scale=scale, x=3.5)) as world:
        session = Session(
            SimulatedRobot(world),
            TrainedDetectors(),
            scene=world.scene,
            recorder=Recorder.disabled(),
            run_log=RunLogger(world, Recorder.disabled()),
            strategy="continuous",
        )
        loop = ContinuousGrasp(session)
        assert not isinstance(session.first_look(), str)
        standing = session.track.position
        walked: dict[float, float] = {}  # Spot's distance from its start at each step
        uses = []  # (time, look, Spot's distance then, the estimate after fusing it)
        fuse = loop._look

        def use(look, *, decide):
            fuse(look, decide=decide)
            uses.append((world.time, look, walked[world.time], session.track.position))

        loop._look = use
        loop._send(SE2(2.7, 0.0, 0.0))
        loop.next_look = world.time
        end = world.time + 3.0
        while world.time < end:
            base = world.robot.base_pose()
            walked[world.time] = float(np.hypot(base.x, base.y))
            loop._tick(decide=False)
        session.close()
    assert len(uses) >= 5
    for used_at, look, _, estimate in uses:
        assert used_at >= look.exposed_at + latency - 1e-9
        assert all(m.time <= used_at - latency + 1e-9 for m in look.measurements)
        assert np.linalg.norm(estimate[:2] - standing[:2]) < 0.05
    moved = [distance - walked[look.exposed_at] for _, look, distance, _ in uses]
    assert max(moved) > 0.2  # Spot walked on between exposure and use (~1 m/s x >= 0.26 s)


@pytest.mark.slow
@pytest.mark.parametrize("strategy", STRATEGIES)
def test_every_search_a_strategy_runs_is_charged(strategy, monkeypatch):
    """Every IK iteration and collision check that any planner of a run tallied (grasp
    choices, base goals, the hover, planned ways, the descent check, the stationary grasp's
    plans) was charged on the run's clock: a search added without its charge fails here."""
    planners: list[GraspPlanner] = []
    monkeypatch.setattr(GraspPlanner, "__init__", _recording(GraspPlanner.__init__, planners))
    charged = _charged_work(monkeypatch)
    result = run_dynamic_grasp(
        load_scene(CONFIGS / "dynamic_exact.yaml"),
        strategy=strategy,
        detect=TrainedDetectors(),
        recorder=Recorder.disabled(),
    )
    tallied = Work()
    for planner in planners:
        tallied.add(planner.work)
    assert tallied.ik_iterations > 0, result.failure
    assert charged == tallied


def _charged_work(monkeypatch) -> Work:
    """The work every clock charges from now on, summed (ComputeClock.search spied on)."""
    charged = Work()
    search = ComputeClock.search

    def spied(self, work: Work, *, wall: float) -> float:
        charged.add(work)
        return search(self, work, wall=wall)

    monkeypatch.setattr(ComputeClock, "search", spied)
    return charged


def _recording(init, made: list):
    """`init`, which also keeps each object it initialises in `made`."""

    def recording(self, *args, **kwargs):
        init(self, *args, **kwargs)
        made.append(self)

    return recording
