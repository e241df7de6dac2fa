"""Spot through bosdyn-client 5.2: the base and body-camera half of the `Robot` protocol
(spotgrasp/robot.py), and `SpotRobot`, which joins it to an arm half and a clock.

The session does what the SDK asks of a client that moves Spot: authenticate, time sync, an
e-stop endpoint kept checked in, the body lease taken and kept by LeaseKeepAlive, motors on.
Goals are `synchro_se2_trajectory_point_command`s in odom with Spot's velocity limits, with an
end time; velocities `synchro_velocity_command`s; stops `stop_command`s. Odometry (odom ->
body, odom -> flat_body, body velocity) is read from the robot state once a control period.
Every RPC has a deadline; a failed one, a lapsed lease or a stopped e-stop raise `RobotLost`
after telling Spot to stop where that can still reach it.
"""

from __future__ import annotations

import contextlib
import logging
import math
import time
from dataclasses import dataclass

import bosdyn.client
import bosdyn.client.lease
import numpy as np
from bosdyn.api import basic_command_pb2, geometry_pb2, image_pb2
from bosdyn.api.spot import robot_command_pb2 as spot_command_pb2
from bosdyn.client.estop import EstopClient, EstopEndpoint, EstopKeepAlive
from bosdyn.client.exceptions import LeaseUseError
from bosdyn.client.image import ImageClient, build_image_request
from bosdyn.client.lease import LeaseClient, LeaseKeepAlive, LeaseResponseError
from bosdyn.client.robot_command import RobotCommandBuilder, RobotCommandClient
from bosdyn.client.robot_state import RobotStateClient

from spotgrasp.geometry import SE2, Pose
from spotgrasp.robot import DEFAULT_BASE_LIMITS, BaseLimits, BaseStatus, CameraFrame, RobotLost
from spotgrasp.spot.convert import BODY, FLAT_BODY, ODOM, SOURCES, frame_of, odom_pose

log = logging.getLogger(__name__)

RPC_TIMEOUT = 5.0  # s: every call's deadline; a Spot on a good link answers in milliseconds
TIME_SYNC_TIMEOUT = 10.0  # s to establish time sync (the SDK's TimeSyncThread samples fast first)
# s without a check-in before Spot stops: the SDK's examples' value (EstopKeepAlive checks in
# at a third of it)
ESTOP_TIMEOUT = 9.0
# s between lease retains (the SDK's default is 2 s): a lease taken away is learnt of within
# this, and a run must end within 1 s of losing it (issue 36; a stop-and-go walk sends Spot
# nothing else for seconds at a time: at 1 s, a sequential run ended 0.98 s after the loss)
LEASE_INTERVAL = 0.25
POWER_TIMEOUT = 20.0  # s for the motors to power on (a real Spot takes a few seconds)
# s of wall time a goal stays valid: the end time Spot requires against runaway commands. Long
# enough for a walk with the strategy's thinking in between; the strategies resend goals.
GOAL_VALID = 120.0
CLIENT_NAME = "spotgrasp"
# Spot's SE2 trajectory feedback (5.x names) as our statuses
STATUS = {
    basic_command_pb2.SE2TrajectoryCommand.Feedback.STATUS_IN_PROGRESS: BaseStatus.GOING,
    basic_command_pb2.SE2TrajectoryCommand.Feedback.STATUS_STOPPING: BaseStatus.NEAR,
    basic_command_pb2.SE2TrajectoryCommand.Feedback.STATUS_STOPPED: BaseStatus.AT,
}
PIXELS = {
    "spot_left": image_pb2.Image.PIXEL_FORMAT_GREYSCALE_U8,
    "spot_right": image_pb2.Image.PIXEL_FORMAT_GREYSCALE_U8,
}


@dataclass(frozen=True)
class SpotAddress:
    """Where Spot is, and the certificate that signs its services (None: Boston Dynamics'
    own, which a real Spot's are signed with)."""

    host: str
    port: int = 443
    certificate: str | None = None


def parse_address(text: str) -> tuple[str, int]:
    """HOST:PORT (or HOST, port 443) -> (host, port); ValueError if malformed."""
    host, sep, port = text.rpartition(":")
    if not sep:
        host, port = text, "443"
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"--spot: expected HOST:PORT, got '{text}'")
    return host, int(port)


class RoundTrips:
    """The wall time of every call, by method: what the link to Spot costs."""

    def __init__(self) -> None:
        self.seconds: dict[str, list[float]] = {}

    def record(self, method: str, seconds: float) -> None:
        self.seconds.setdefault(method, []).append(seconds)

    def summary(self) -> dict[str, dict[str, float]]:
        """Per method: calls, median and 90th percentile in milliseconds."""
        return {
            method: {
                "calls": len(times),
                "median_ms": round(1e3 * float(np.median(times)), 3),
                "p90_ms": round(1e3 * float(np.percentile(times, 90)), 3),
            }
            for method, times in sorted(self.seconds.items())
        }


def failure_reason(error: Exception) -> str:
    """A run's failure from an SDK error: the lease lost, the link lost, or Spot refusing."""
    name = type(error).__name__
    if isinstance(error, LeaseUseError | bosdyn.client.lease.Error | LeaseResponseError):
        return f"spot_lease_lost: {name}"
    if isinstance(error, bosdyn.client.RpcError):
        return f"spot_connection_lost: {name}"
    return f"spot_refused: {name}: {error}".strip()


def velocity_limits(limits: BaseLimits) -> spot_command_pb2.MobilityParams:
    speed = geometry_pb2.SE2Velocity(
        linear=geometry_pb2.Vec2(x=limits.forward, y=limits.sideways), angular=limits.turn
    )
    slowest = geometry_pb2.SE2Velocity(
        linear=geometry_pb2.Vec2(x=-limits.forward, y=-limits.sideways), angular=-limits.turn
    )
    return spot_command_pb2.MobilityParams(
        vel_limit=geometry_pb2.SE2VelocityLimit(max_vel=speed, min_vel=slowest)
    )


class SpotBase:
    """Spot's base and front cameras over one authenticated bosdyn session."""

    def __init__(
        self,
        address: SpotAddress,
        username: str,
        password: str,
        *,
        round_trips: RoundTrips | None = None,
    ):
        sdk = bosdyn.client.create_standard_sdk(CLIENT_NAME)
        sdk.load_robot_cert(address.certificate)
        self.robot = sdk.create_robot(address.host)
        self.robot.update_secure_channel_port(address.port)
        self.lost: str | None = None
        self.round_trips = round_trips
        self._keepalives: list = []
        self.lease: LeaseKeepAlive | None = None  # acquired once set
        # leaving the SDK's robot stops its token and time-sync threads
        self._session = contextlib.ExitStack()
        self._session.enter_context(self.robot)
        try:
            self.robot.authenticate(username, password, timeout=RPC_TIMEOUT)
            self.robot.start_time_sync()
            self.robot.time_sync.wait_for_sync(timeout_sec=TIME_SYNC_TIMEOUT)
            self.commands = self.robot.ensure_client(RobotCommandClient.default_service_name)
            self.states = self.robot.ensure_client(RobotStateClient.default_service_name)
            self.images = self.robot.ensure_client(ImageClient.default_service_name)
            estop = self.robot.ensure_client(EstopClient.default_service_name)
            endpoint = EstopEndpoint(estop, CLIENT_NAME, ESTOP_TIMEOUT)
            endpoint.force_simple_setup()
            self.estop = EstopKeepAlive(endpoint)
            self._keepalives.append(self.estop)
            leases = self.robot.ensure_client(LeaseClient.default_service_name)
            self.leases = leases
            self.lease = LeaseKeepAlive(
                leases,
                must_acquire=True,
                return_at_exit=False,  # by close(), unless the lease or the link was lost
                rpc_interval_seconds=LEASE_INTERVAL,
                on_failure_callback=self._lease_failed,
            )
            self._keepalives.append(self.lease)
            if not self.robot.is_powered_on(timeout=RPC_TIMEOUT):
                self.robot.power_on(timeout_sec=POWER_TIMEOUT)
        except bosdyn.client.Error:
            self.close()
            raise
        self.params = velocity_limits(DEFAULT_BASE_LIMITS)
        self._trajectory_id: int | None = None

    def close(self) -> None:
        """End the session, leaving no thread of it running: the keepalives stop and the lease
        goes back, unless the lease or the link is lost (then Spot is told nothing more)."""
        for keepalive in reversed(self._keepalives):
            keepalive.shutdown()
        if self.lost is None and self.lease is not None:
            try:
                lease = self.lease.lease_wallet.get_lease()
                self.leases.return_lease(lease, timeout=RPC_TIMEOUT)
            except (bosdyn.client.Error, bosdyn.client.lease.Error) as error:
                log.warning("spot: the lease did not go back (%s)", error)
        self._keepalives.clear()
        self._session.close()
        self.robot.shutdown()  # its channels

    def _lease_failed(self, error: Exception) -> None:
        """The keepalive could not retain the lease: taken away, revoked, or unreachable."""
        if self.lost is None:
            reason = failure_reason(error)
            lease = reason.startswith("spot_lease_lost")
            self.lost = reason if lease else f"spot_lease_lost: {reason}"

    def check(self) -> None:
        """Raise RobotLost if the lease or the e-stop has lapsed (from their keepalives)."""
        if self.lost is None and self.estop.status_queue.qsize():
            status, message = self.estop.status_queue.get_nowait()
            if status != EstopKeepAlive.KeepAliveStatus.OK:
                self.lost = f"spot_estop_lost: {message}"
        if self.lost is not None:
            raise RobotLost(self.lost)

    def call(self, method, *args, **kwargs):
        """One RPC with a deadline; a failure is a lost robot."""
        if self.lost is not None:
            raise RobotLost(self.lost)
        started = time.perf_counter()
        try:
            return method(*args, timeout=RPC_TIMEOUT, **kwargs)
        except (bosdyn.client.Error, bosdyn.client.lease.Error) as error:
            self.lost = failure_reason(error)
            raise RobotLost(self.lost) from error
        finally:
            if self.round_trips is not None:
                self.round_trips.record(method.__name__, time.perf_counter() - started)

    # --- commands ---------------------------------------------------------------------------
    def _command(self, command, *, valid_for: float) -> int:
        return self.call(
            self.commands.robot_command,
            command,
            end_time_secs=time.time() + valid_for,
            timesync_endpoint=self.robot.time_sync.endpoint,
        )

    def command_goal(self, goal: SE2) -> None:
        command = RobotCommandBuilder.synchro_se2_trajectory_point_command(
            goal.x, goal.y, goal.yaw, frame_name=ODOM, params=self.params
        )
        self._trajectory_id = self._command(command, valid_for=GOAL_VALID)

    def command_velocity(self, velocity: tuple[float, float, float], duration: float) -> None:
        if not math.isfinite(duration):
            raise ValueError("Spot takes velocities with an end time: give a finite duration")
        command = RobotCommandBuilder.synchro_velocity_command(*velocity, params=self.params)
        self._command(command, valid_for=duration)
        self._trajectory_id = None

    def stop(self) -> None:
        self.call(self.commands.robot_command, RobotCommandBuilder.stop_command())
        self._trajectory_id = None

    def stop_if_reachable(self) -> None:
        """A last stop once the session is lost: through whatever still answers."""
        try:
            self.commands.robot_command(RobotCommandBuilder.stop_command(), timeout=RPC_TIMEOUT)
        except bosdyn.client.Error as error:
            log.warning("spot: the stop did not reach Spot (%s): its keepalives stop it", error)

    def status(self) -> BaseStatus:
        if self._trajectory_id is None:
            return BaseStatus.IDLE
        response = self.call(self.commands.robot_command_feedback, self._trajectory_id)
        mobility = response.feedback.synchronized_feedback.mobility_command_feedback
        if mobility.status != basic_command_pb2.RobotCommandFeedbackStatus.STATUS_PROCESSING:
            return BaseStatus.IDLE
        return STATUS.get(mobility.se2_trajectory_feedback.status, BaseStatus.GOING)

    # --- sensing ----------------------------------------------------------------------------
    def odometry(self) -> tuple[SE2, Pose, np.ndarray]:
        """(odom -> flat_body as SE2, odom -> body, body velocity (vx, vy, wz) in odom)."""
        state = self.call(self.states.get_robot_state).kinematic_state
        flat = odom_pose(state.transforms_snapshot, FLAT_BODY)
        yaw = float(flat.rotation.as_euler("xyz")[2])
        twist = state.velocity_of_body_in_odom
        velocity = np.array([twist.linear.x, twist.linear.y, twist.angular.z])
        base = SE2(float(flat.position[0]), float(flat.position[1]), yaw)
        return base, odom_pose(state.transforms_snapshot, BODY), velocity

    def capture(self, camera: str, exposed_at: float) -> CameraFrame:
        image_source, depth_source = SOURCES[camera]
        requests = [
            build_image_request(
                image_source, pixel_format=PIXELS[camera], image_format=image_pb2.Image.FORMAT_RAW
            ),
            build_image_request(
                depth_source,
                pixel_format=image_pb2.Image.PIXEL_FORMAT_DEPTH_U16,
                image_format=image_pb2.Image.FORMAT_RAW,
            ),
        ]
        responses = self.call(self.images.get_image, requests)
        return frame_of(camera, list(responses), exposed_at)
