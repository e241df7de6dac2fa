"""Spot over its own SDK: the simulation served as Spot's gRPC services (serve-spot) and driven
through bosdyn-client over TCP, TLS and all. A grasp lifts the bear; a lease taken away or a
connection cut mid-walk stops Spot and ends the run with its reason; bad --spot input is one
line and exit 2."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import torchvision  # noqa: F401 (before this process's first EGL world: after it, it segfaults)

from spotgrasp.config import load_scene
from spotgrasp.spot.backend import SpotAddress
from spotgrasp.spot.server import Account, SpotServer, serve
from spotgrasp.spot.state import LEASE_TIMEOUT

REPO = Path(__file__).resolve().parents[1]
SCENE = REPO / "configs" / "scene.yaml"  # the bear 3 m ahead
ACCOUNT = Account("tester", "not-a-secret")
WALKING = 0.3  # m/s: Spot is walking
SABOTAGE_WAIT = 120.0  # s of wall time for Spot to start walking (a loaded machine is slow)


@pytest.fixture
def account_env(monkeypatch) -> dict[str, str]:
    monkeypatch.setenv("BOSDYN_CLIENT_USERNAME", ACCOUNT.username)
    monkeypatch.setenv("BOSDYN_CLIENT_PASSWORD", ACCOUNT.password)
    return {**os.environ}


def spotgrasp(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "spotgrasp", *args],
        capture_output=True,
        text=True,
        timeout=600,
        env=env,
    )


@pytest.fixture
def served(account_env, tmp_path) -> Iterator[tuple[SpotServer, SpotAddress]]:
    """serve-spot in this process (its world on its own thread), for tests that look inside."""
    server = serve(load_scene(SCENE), ACCOUNT)
    cert = tmp_path / "spot.pem"
    cert.write_bytes(server.certificate)
    try:
        yield server, SpotAddress("127.0.0.1", server.port, str(cert))
    finally:
        server.stop()


class Proxy:
    """A TCP relay between client and server whose connections can be cut, like a radio link."""

    def __init__(self, port: int):
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.port = self.listener.getsockname()[1]
        self.target = port
        self.sockets: list[socket.socket] = []
        self.lock, self.cut_off = threading.Lock(), False
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self) -> None:
        while True:
            try:
                client, _ = self.listener.accept()
            except OSError:
                return
            server = socket.create_connection(("127.0.0.1", self.target))
            with self.lock:  # a connection accepted as the link is cut is cut too
                self.sockets += [client, server]
                if self.cut_off:
                    self._close()
                    return
            for a, b in ((client, server), (server, client)):
                threading.Thread(target=self._pipe, args=(a, b), daemon=True).start()

    @staticmethod
    def _pipe(source: socket.socket, sink: socket.socket) -> None:
        try:
            while data := source.recv(65536):
                sink.sendall(data)
        except OSError:
            pass

    def cut(self) -> None:
        with self.lock:
            self.cut_off = True
            self.listener.close()
            self._close()

    def _close(self) -> None:
        for s in self.sockets:
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            s.close()


def when_walking(server: SpotServer, act: Callable[[], None]) -> threading.Event:
    """Call `act` once the served Spot walks (from the server's own world), unless the returned
    event is set first (the run ended)."""
    ended = threading.Event()

    def watch() -> None:
        end = time.time() + SABOTAGE_WAIT
        while time.time() < end and not ended.is_set():
            speed = server.state.run(lambda: server.state.world.robot.base_velocity_odom()[:2])
            if (speed @ speed) ** 0.5 > WALKING:
                act()
                return
            time.sleep(0.05)

    threading.Thread(target=watch, daemon=True).start()
    return ended


def grasp(address: SpotAddress) -> dict:
    from spotgrasp.deploy import grasp_over_spot
    from spotgrasp.tasks.perceive import TrainedDetectors

    result = grasp_over_spot(
        address, load_scene(SCENE), strategy="continuous", detect=TrainedDetectors()
    )
    return result.to_json()


def standing(server: SpotServer) -> float:
    """Spot's speed after a second more of physics under its last command."""
    world = server.state.world

    def settle() -> float:
        world.run(1.0)
        speed = world.robot.base_velocity_odom()[:2]
        return float((speed @ speed) ** 0.5)

    return server.state.run(settle)


@pytest.mark.slow
def test_a_continuous_grasp_over_serve_spot_lifts_the_bear(account_env, tmp_path):
    """serve-spot and grasp-dynamic --spot as a user runs them: two processes, one TCP port."""
    cert = tmp_path / "spot.pem"
    server = subprocess.Popen(
        [sys.executable, "-m", "spotgrasp", "serve-spot", "--scene", str(SCENE), "--json"]
        + ["--cert-out", str(cert)],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        env=account_env,
    )
    try:
        ready = json.loads(server.stdout.readline())
        run = spotgrasp(
            *("grasp-dynamic", "--scene", str(SCENE), "--strategy", "continuous", "--json"),
            *("--spot", f"127.0.0.1:{ready['port']}", "--spot-cert", str(cert)),
            env=account_env,
        )
    finally:
        server.terminate()
        server.wait(timeout=60)
    assert run.returncode == 0, run.stderr[-2000:]
    result = json.loads(run.stdout)
    assert result["success"], result
    assert result["lift_height_m"] >= 0.10
    assert server.returncode == 0  # it stopped cleanly on SIGTERM


@pytest.mark.slow
def test_a_lease_taken_mid_walk_stops_spot_and_ends_the_run(served):
    import bosdyn.client
    from bosdyn.client.lease import LeaseClient

    server, address = served

    def take_lease() -> None:
        sdk = bosdyn.client.create_standard_sdk("intruder")
        sdk.load_robot_cert(address.certificate)
        other = sdk.create_robot(address.host)
        other.update_secure_channel_port(address.port)
        other.authenticate(ACCOUNT.username, ACCOUNT.password, timeout=5.0)
        other.ensure_client(LeaseClient.default_service_name).take(timeout=5.0)

    ended = when_walking(server, take_lease)
    result = grasp(address)
    ended.set()
    assert not result["success"]
    assert result["failure"].startswith("spot_lease_lost"), result["failure"]
    assert "lease taken by another client" in server.state.stops
    assert standing(server) < 0.05


@pytest.mark.slow
def test_a_connection_cut_mid_walk_stops_spot_and_ends_the_run(served):
    server, address = served
    proxy = Proxy(address.port)
    ended = when_walking(server, proxy.cut)
    began = time.time()
    result = grasp(SpotAddress(address.host, proxy.port, address.certificate))
    ended.set()
    assert not result["success"]
    assert result["failure"].startswith("spot_"), result["failure"]  # connection or lease lost
    assert time.time() - began < SABOTAGE_WAIT + 30.0  # ended, no hang
    deadline = time.time() + 10 * LEASE_TIMEOUT  # the server's: a few missed retains
    lapses = {"lease not retained", "e-stop not checked in"}
    while not lapses & set(server.state.stops) and time.time() < deadline:
        time.sleep(0.1)
    assert lapses & set(server.state.stops), server.state.stops
    assert standing(server) < 0.05


@pytest.mark.parametrize(
    "spot, message",
    [("robot:port", "expected HOST:PORT"), ("127.0.0.1:1", "no session with Spot")],
)
def test_bad_spot_input_is_one_line_and_exit_2(account_env, spot, message):
    run = spotgrasp("grasp-dynamic", "--scene", str(SCENE), "--spot", spot, env=account_env)
    assert run.returncode == 2, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], run.stderr


def test_missing_credentials_are_one_line_and_exit_2(monkeypatch):
    monkeypatch.delenv("BOSDYN_CLIENT_USERNAME", raising=False)
    monkeypatch.delenv("BOSDYN_CLIENT_PASSWORD", raising=False)
    run = spotgrasp("serve-spot", "--scene", str(SCENE))
    assert run.returncode == 2
    assert run.stderr.strip().count("\n") == 0 and "BOSDYN_CLIENT_USERNAME" in run.stderr


def test_a_plain_sdk_script_reads_odometry_and_the_front_left_fisheye(served):
    """DESIGN §3.5: the SDK's own session steps, then robot state and an image, no spotgrasp."""
    import bosdyn.client
    from bosdyn.api import image_pb2
    from bosdyn.client.frame_helpers import get_odom_tform_body
    from bosdyn.client.image import ImageClient
    from bosdyn.client.robot_state import RobotStateClient

    server, address = served
    sdk = bosdyn.client.create_standard_sdk("plain-script")
    sdk.load_robot_cert(address.certificate)
    robot = sdk.create_robot(address.host)
    robot.update_secure_channel_port(address.port)
    robot.authenticate(ACCOUNT.username, ACCOUNT.password, timeout=5.0)
    robot.start_time_sync()
    try:
        robot.time_sync.wait_for_sync(timeout_sec=10.0)
        state = robot.ensure_client(RobotStateClient.default_service_name).get_robot_state()
        odom_body = get_odom_tform_body(state.kinematic_state.transforms_snapshot)
        truth = server.state.run(server.state.world.robot.body_pose)
        assert abs(odom_body.x - truth.position[0]) < 1e-9
        assert abs(odom_body.z - truth.position[2]) < 1e-9
        images = robot.ensure_client(ImageClient.default_service_name)
        (reply,) = images.get_image_from_sources(["frontleft_fisheye_image"])
        assert reply.status == image_pb2.ImageResponse.STATUS_OK
        assert (reply.shot.image.rows, reply.shot.image.cols) == (480, 640)  # rotated, as Spot's
        assert reply.source.HasField("kannala_brandt")
    finally:
        robot.stop_time_sync()


def test_a_goal_slower_than_the_modelled_limits_is_refused(served):
    """The simulated base walks at the limits its error model was measured at: a goal asking
    for lower ones is refused, not silently walked faster."""
    from spotgrasp.geometry import SE2
    from spotgrasp.robot import BaseLimits, RobotLost
    from spotgrasp.spot.backend import SpotBase, velocity_limits

    _, address = served
    base = SpotBase(address, ACCOUNT.username, ACCOUNT.password)
    try:
        base.command_goal(SE2(0.5, 0.0, 0.0))  # at the modelled limits: taken
        base.params = velocity_limits(BaseLimits(forward=0.3))
        with pytest.raises(RobotLost, match="spot_refused: UnsupportedError"):
            base.command_goal(SE2(1.0, 0.0, 0.0))
    finally:
        base.close()


def test_a_scene_other_than_the_served_one_is_refused(served, make_scene):
    from spotgrasp.spot.session import SpotUnavailable, served_robot

    _, address = served
    with pytest.raises(SpotUnavailable, match="serve-spot serves scene"):
        with served_robot(address, make_scene(None)):
            pass


def test_the_served_judge_gives_the_served_worlds_verdict(served):
    """The judge's evidence crosses the wire whole: a client scores the run as in-process."""
    from spotgrasp.spot.session import served_robot

    server, address = served
    with served_robot(address, load_scene(SCENE)) as (robot, judge):
        robot.step()
        assert judge.verdict() == server.state.run(server.state.world.verdict)
