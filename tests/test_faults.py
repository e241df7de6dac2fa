"""Faults on purpose (scene key `faults`, spotgrasp/faults.py): each strikes what it names, when
it says, and nothing else; a run under one never hangs and ends with a reason; after the lease
is taken or the connection cut over serve-spot, Spot is told nothing more and the run ends
within 1 s with its own failure."""

from __future__ import annotations

import math
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import torchvision  # noqa: F401 (before this process's first EGL world: after it, it segfaults)

from spotgrasp.config import ConfigError, FaultsConfig
from spotgrasp.faults import STUMBLE_TIME, FaultPlan
from spotgrasp.sim.cameras import FrameLost
from spotgrasp.sim.world import World
from spotgrasp.tasks.compute import ComputeClock
from spotgrasp.tasks.execution import COMMAND_DEADLINE, Executor
from spotgrasp.tasks.run_log import UNRECORDED

BEAR = [{"name": "bear", "class": "teddy_bear", "x": 3.0, "y": 0.0}]


def plan(seed: int = 0, **faults) -> FaultPlan:
    fault_plan = FaultPlan(FaultsConfig.model_validate(faults), seed)
    fault_plan.begin(10.0)
    return fault_plan


@pytest.mark.parametrize(
    ("faults", "message"),
    [
        ({"stumbel": {"at_s": 1.0}}, "faults.stumbel: unknown key"),
        ({"stumble": {"at_s": 1.0, "psh_m": 0.1}}, "faults.stumble.psh_m: unknown key"),
        ({"frame_blackout": {"at_s": 1.0}}, "faults.frame_blackout.duration_s: missing"),
        ({"depth_blackout": {"at_s": 1, "duration_s": 1, "camera": "wrst"}}, "camera: must be"),
        ({"detector_miss": {"at_s": 0, "burst_s": 2, "every_s": 1}}, "burst_s: must be <"),
        ({"frames_dropped": {"rate": 1.5}}, "faults.frames_dropped.rate: must be <= 1"),
    ],
)
def test_a_fault_with_a_typo_is_refused_with_its_key_path(make_scene, faults, message):
    with pytest.raises(ConfigError, match=message):
        make_scene(BEAR, faults=faults)


def test_nothing_strikes_before_the_run_starts_or_outside_a_window():
    fault_plan = FaultPlan(
        FaultsConfig.model_validate(
            {"frame_blackout": {"camera": "wrist", "at_s": 1.0, "duration_s": 0.5}}
        ),
        0,
    )
    assert not fault_plan.frame_lost("wrist", 100.0)  # not begun
    fault_plan.begin(10.0)
    lost = {t: fault_plan.frame_lost("wrist", 10.0 + t) for t in (0.9, 1.0, 1.4, 1.5)}
    assert lost == {0.9: False, 1.0: True, 1.4: True, 1.5: False}
    assert not fault_plan.frame_lost("spot_left", 11.2)  # another camera
    assert fault_plan.summary() == {"frame_blackout": {"first_s": 1.0, "count": 2}}


def test_frames_drop_at_their_rate_and_replay_from_the_seed():
    def drops(seed: int) -> list[bool]:
        fault_plan = plan(seed, frames_dropped={"camera": "wrist", "rate": 0.2})
        return [fault_plan.frame_lost("wrist", 10.0 + 0.2 * i) for i in range(2000)]

    assert np.mean(drops(1)) == pytest.approx(0.2, abs=0.03)
    assert drops(1) == drops(1)
    assert drops(1) != drops(2)


def test_the_detector_misses_the_target_in_bursts():
    class Box:
        def __init__(self, label):
            self.label = label

    class Frame:
        def __init__(self, time):
            self.time = time

    fault_plan = plan(detector_miss={"at_s": 1.0, "burst_s": 0.5, "every_s": 1.5})
    detect = fault_plan.blind(lambda frame, **_: [Box("teddy_bear"), Box("duck")], "teddy_bear")
    labels = {t: [b.label for b in detect(Frame(10.0 + t))] for t in (0.5, 1.2, 1.7, 2.6, 3.2)}
    assert labels == {
        0.5: ["teddy_bear", "duck"],
        1.2: ["duck"],  # the first burst, 1.0-1.5
        1.7: ["teddy_bear", "duck"],
        2.6: ["duck"],  # the second, 2.5-3.0
        3.2: ["teddy_bear", "duck"],
    }


class StandingRobot:
    """The least `Robot` an executor steps: a clock, and the Spot commands it was sent."""

    timestep = 0.01

    def __init__(self):
        self.time = 10.0
        self.arrived: list[tuple[str, float]] = []

    def step(self) -> None:
        self.time = round(self.time + self.timestep, 6)


def test_a_lost_command_arrives_once_sent_again_and_the_next_waits_behind_it(make_scene):
    robot = StandingRobot()
    scene = make_scene(BEAR)
    executor = Executor(robot, scene.compute, UNRECORDED, plan(command_lost={"at_s": 1.0}))
    latency = executor.compute.command("spot")
    robot.time = 11.0
    executor.send("spot", lambda: robot.arrived.append(("lost", robot.time)))
    executor.send("spot", lambda: robot.arrived.append(("next", robot.time)))
    executor.send("arm", lambda: robot.arrived.append(("arm", robot.time)))
    executor.wait(2.0)
    [(_, arm), (first, lost), (second, after)] = robot.arrived
    assert (first, second) == ("lost", "next")
    assert arm == pytest.approx(11.0 + executor.compute.command("arm"), abs=0.011)
    assert lost == pytest.approx(11.0 + 2 * latency + COMMAND_DEADLINE, abs=0.011)
    assert after == pytest.approx(lost, abs=0.011)
    robot.time = 13.0  # one command lost: the later ones arrive on time
    executor.send("spot", lambda: robot.arrived.append(("later", robot.time)))
    executor.wait(1.0)
    assert robot.arrived[-1][1] == pytest.approx(13.0 + latency, abs=0.011)


def test_a_latency_spike_multiplies_every_charge_within_it(make_scene):
    robot = StandingRobot()
    config = make_scene(BEAR).compute
    spike = plan(latency_spike={"at_s": 1.0, "duration_s": 1.0, "factor": 5.0})
    clock = ComputeClock(config, spike=lambda: spike.compute_factor(robot.time))
    charges = {}
    for t in (0.5, 1.5, 2.5):
        robot.time = 10.0 + t
        charges[t] = (clock.look(wall=0.0, frames=1, passes=1), clock.command("spot"))
    assert charges[1.5][0] == pytest.approx(5 * charges[0.5][0])
    assert charges[1.5][1] == pytest.approx(5 * charges[0.5][1])
    assert charges[2.5] == charges[0.5]


def sideways_path(world: World, seconds: float) -> list[tuple[float, float]]:
    """Spot walks straight ahead: its true and believed sideways position each step."""
    world.robot.command_base_velocity((0.8, 0.0, 0.0), math.inf)
    path = []
    for _ in range(round(seconds / world.sim.timestep)):
        world.step()
        path.append((world.robot.true_base_pose().y, world.robot.base_pose().y))
    return path


def test_a_stumble_pushes_walking_spot_to_its_left_once_and_it_walks_back(make_scene):
    """Spot walks straight ahead; with the stumble its body is pushed most of the 0.1 m to its
    left (its controller already leans against it) within STUMBLE_TIME of starting to walk
    after the fault's time, its odometry feels it, and it walks back onto its line."""
    faults = {"stumble": {"at_s": 0.5, "push_m": 0.1}}
    with World(make_scene(BEAR, sway=0.0)) as world:
        plain = sideways_path(world, 3.0)
    with World(make_scene(BEAR, sway=0.0, faults=faults)) as world:
        pushed = sideways_path(world, 3.0)
        assert world.faults.summary() == {"stumble": {"first_s": pytest.approx(0.5), "count": 1}}
    assert max(abs(true) for true, _ in plain) < 1e-3
    assert 0.06 < max(true for true, _ in pushed) < 0.1
    assert all(believed == pytest.approx(true, abs=1e-6) for true, believed in pushed)
    assert abs(pushed[-1][0]) < 0.03


def test_a_standing_spot_does_not_stumble(make_scene):
    faults = {"stumble": {"at_s": 0.0, "push_m": 0.1}}
    with World(make_scene(BEAR, faults=faults)) as world:
        start = world.robot.true_base_pose()
        world.run(3 * STUMBLE_TIME)
        assert world.robot.true_base_pose().y == pytest.approx(start.y, abs=1e-4)
        assert world.faults.summary() == {}


def test_a_blacked_out_camera_delivers_nothing_and_a_dark_one_no_depth(make_scene):
    faults = {
        "frame_blackout": {"camera": "wrist", "at_s": 0.0, "duration_s": 1.0},
        "depth_blackout": {"camera": "spot_left", "at_s": 0.0, "duration_s": 1.0},
    }
    with World(make_scene(BEAR, faults=faults)) as world:
        with pytest.raises(FrameLost):
            world.capture("wrist")
        recorded = world.capture("wrist", rng=np.random.default_rng(0))  # a recording's own
        assert recorded.depth_mm.any()
        dark = world.capture("spot_left")
        assert dark.image.any() and not dark.depth_mm.any()
        world.run(1.0)
        assert world.capture("wrist").depth_mm.any()
        assert world.capture("spot_left").depth_mm.any()


def test_a_link_fault_in_process_is_refused_in_one_line(tmp_path, make_scene):
    from spotgrasp.config import scene_yaml

    path = tmp_path / "cut.yaml"
    path.write_text(scene_yaml(make_scene(BEAR, faults={"connection_cut": {"at_s": 1.0}})))
    run = subprocess.run(
        [sys.executable, "-m", "spotgrasp", "grasp-dynamic", "--scene", str(path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 2
    assert (
        run.stderr.strip()
        .splitlines()[-1]
        .endswith(
            "faults.connection_cut: strikes the link to a Spot served by serve-spot: run the "
            "scene with --spot (bench --faults does), or leave it out"
        )
    )


SESSION_THREADS = ("token_manager", "TimeSync", "LeaseKeepAlive", "EstopKeepAlive")


def session_threads() -> list[str]:
    """Threads of a bosdyn session still running (the SDK's own names and classes)."""
    return [
        f"{t.name} {type(t).__name__}"
        for t in threading.enumerate()
        if any(n in t.name or n in type(t).__name__ for n in SESSION_THREADS)
    ]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("fault", "failure"),
    [("lease_taken", "spot_lease_lost"), ("connection_cut", "spot_connection_lost")],
)
def test_a_link_fault_mid_walk_ends_the_run_within_a_second_telling_spot_nothing(
    make_scene, tmp_path, fault, failure
):
    """Over serve-spot in this process: the scene's fault strikes while Spot walks to a bear
    3 m ahead; the run ends with the fault's own failure within 1 s of it, Spot hears no
    command after it, and no thread of the session is left running."""
    from spotgrasp.deploy import grasp_over_spot
    from spotgrasp.spot.backend import SpotAddress
    from spotgrasp.spot.server import Account, serve
    from spotgrasp.tasks.perceive import TrainedDetectors

    account = Account("tester", "not-a-secret")
    scene = make_scene(BEAR, faults={fault: {"at_s": 2.5}})
    events: list[dict] = []
    server = serve(scene, account, on_event=events.append)
    try:
        cert = tmp_path / "spot.pem"
        cert.write_bytes(server.certificate)
        result = grasp_over_spot(
            SpotAddress("127.0.0.1", server.port, str(cert)),
            scene,
            strategy="continuous",
            detect=TrainedDetectors(),
            account=(account.username, account.password),
        )
        ended = time.time()
        world = server.state.world
        server.state.run(lambda: world.run(1.0))  # a second more under Spot's last command
        speed = float(np.hypot(*world.robot.base_velocity_odom()[:2]))
    finally:
        server.stop()
    struck = next(e for e in events if "fault" in e)
    assert struck["fault"] == fault
    assert not result.success
    assert result.failure.startswith(failure), result.failure
    assert ended - struck["wall_time"] < 1.0
    assert not [e for e in events if "command" in e]
    assert session_threads() == []
    if fault == "lease_taken":  # the new owner stopped Spot; a cut leaves it walking on
        assert speed < 0.05


def test_the_faults_benchmark_reports_each_fault_and_what_followed_a_lost_link(
    monkeypatch, tmp_path
):
    import json

    from typer.testing import CliRunner

    import executor_jobs
    from spotgrasp.bench import faults as faults_bench
    from spotgrasp.cli import app

    monkeypatch.setattr(faults_bench, "_run_one", executor_jobs.fake_fault_trial)
    options = ["bench", "--faults", "stumble,connection_cut", "--scenes", "2", "--seed", "5"]
    result = CliRunner().invoke(
        app, [*options, "--strategies", "continuous", "--workers", "1", "--out", str(tmp_path)]
    )
    assert result.exit_code == 0, result.output
    report = json.loads((tmp_path / "faults.json").read_text())
    rows = {row["fault"]: row for row in report["rows"]}
    assert rows["stumble"]["successes"] == 2 and rows["stumble"]["struck"] == 2
    assert rows["connection_cut"]["failures"] == {"spot_connection_lost: UNAVAILABLE": 2}
    assert rows["connection_cut"]["ended_after_max_s"] == 0.2
    table = (tmp_path / "faults.md").read_text()
    assert "`spotgrasp bench --faults stumble,connection_cut --strategies continuous" in table
    assert "| stumble | continuous | 2/2 (100.0%) | 34.2%-100.0% | 8.50 s | 2 | - |" in table
    assert "| connection_cut | continuous | 0.200 s, 0.200 s | 0 | not by then 2 |" in table


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--faults", "stumbel"], "--faults: expected 'all' or some of none, frames_dropped,"),
        (["--faults", "stumble", "--family", "wide"], "--faults: runs on the standard family"),
    ],
)
def test_bad_faults_options_exit_2_in_one_line(args, message, tmp_path):
    run = subprocess.run(
        [sys.executable, "-m", "spotgrasp", "bench", *args, "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 2
    assert message in run.stderr and "Traceback" not in run.stderr


def test_a_serve_spot_that_ignores_sigterm_is_killed_leaving_nothing_running(monkeypatch):
    from spotgrasp.bench import spot_sdk

    monkeypatch.setattr(spot_sdk, "SERVER_EXIT", 0.5)
    stubborn = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import signal, time; signal.signal(signal.SIGTERM, signal.SIG_IGN); "
            "print('ready', flush=True); time.sleep(60)",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert stubborn.stdout.readline() == "ready\n"
    told, exited = spot_sdk._stop(stubborn)
    assert exited == "killed" and stubborn.poll() is not None
