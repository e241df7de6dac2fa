"""`spotgrasp serve-spot`: the simulation served as Spot's own gRPC services, built on
bosdyn-api's generated servicers, over TLS with a certificate it makes, so that bosdyn-client
drives it exactly as it drives a Spot: auth (a test account from BOSDYN_CLIENT_USERNAME and
BOSDYN_CLIENT_PASSWORD), directory, time sync, lease, e-stop, robot state, robot command and
image, and beside them the simulator's own service (spot/simulator.py: the arm, the clock, the
judge).

Bosdyn timestamps are the server's wall clock, as a Spot's are; the simulated clock only moves on
the simulator's step call. A watchdog stops Spot, as a real one stops, when the lease is not
retained or the e-stop not checked in within their timeouts, and when a command's end time has
passed: a dropped client leaves a standing robot.
"""

from __future__ import annotations

import logging
import math
import secrets
import threading
import time
from collections.abc import Callable
from concurrent import futures
from dataclasses import dataclass
from typing import TypeVar

import grpc
from bosdyn.api import (
    auth_pb2,
    auth_service_pb2_grpc,
    basic_command_pb2,
    directory_pb2,
    directory_service_pb2_grpc,
    estop_pb2,
    estop_service_pb2_grpc,
    header_pb2,
    image_pb2,
    image_service_pb2_grpc,
    lease_pb2,
    lease_service_pb2_grpc,
    robot_command_pb2,
    robot_command_service_pb2_grpc,
    robot_state_pb2,
    robot_state_service_pb2_grpc,
    time_sync_pb2,
    time_sync_service_pb2_grpc,
)

from spotgrasp.config import SceneConfig
from spotgrasp.geometry import SE2
from spotgrasp.robot import BaseStatus, CameraName
from spotgrasp.sim.world import World
from spotgrasp.spot.convert import BODY, FLAT_BODY, SOURCES, frame_responses, snapshot, timestamp
from spotgrasp.spot.simulator import SimulatorService

log = logging.getLogger(__name__)

API_AUTHORITY = "api.spot.robot"  # where the SDK's Robot expects the directory (robot.py)
AUTHORITIES = ("auth.spot.robot", API_AUTHORITY)  # the certificate's names
RESOURCE = "body"  # the lease resource that commands the base
LEASE_TIMEOUT = 3.0  # s without a RetainLease before the lease is revoked (LeaseKeepAlive: 2 s)
WATCH_PERIOD = 0.1  # s between the watchdog's checks
CLOCK = "spotgrasp-serve-spot"  # the time-sync clock identifier
# Our statuses as Spot's SE2 trajectory feedback (5.x names, FACTS §7); IDLE is no trajectory
STATUS_OF = {
    BaseStatus.GOING: basic_command_pb2.SE2TrajectoryCommand.Feedback.STATUS_IN_PROGRESS,
    BaseStatus.NEAR: basic_command_pb2.SE2TrajectoryCommand.Feedback.STATUS_STOPPING,
    BaseStatus.AT: basic_command_pb2.SE2TrajectoryCommand.Feedback.STATUS_STOPPED,
}
SERVICES = {  # directory name -> service type
    "auth": "bosdyn.api.AuthService",
    "directory": "bosdyn.api.DirectoryService",
    "time-sync": "bosdyn.api.TimeSyncService",
    "lease": "bosdyn.api.LeaseService",
    "estop": "bosdyn.api.EstopService",
    "robot-state": "bosdyn.api.RobotStateService",
    "robot-command": "bosdyn.api.RobotCommandService",
    "image": "bosdyn.api.ImageService",
}
FRONT: tuple[CameraName, ...] = ("spot_left", "spot_right")
T = TypeVar("T")


@dataclass(frozen=True)
class Account:
    username: str
    password: str


class SpotState:
    """What the served Spot holds between calls: the world, the token, the lease, the e-stop
    endpoint, the commands. pybullet (and its EGL context) belongs to the thread that made the
    world: every call, and the watchdog's checks, run there, one at a time (`run`), which also
    keeps a served run as deterministic as an in-process one. The watchdog stops Spot when a
    keepalive lapses."""

    def __init__(self, scene: SceneConfig, account: Account, *, lease_timeout: float):
        self.worker = futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="world")
        self.world = self.run(lambda: World(scene))
        self.account = account
        self.token = secrets.token_hex(16)
        self.lease_timeout = lease_timeout
        self.lease: lease_pb2.Lease | None = None
        self.lease_owner = lease_pb2.LeaseOwner()
        self.retained_at = 0.0
        self.estop_endpoint: estop_pb2.EstopEndpoint | None = None
        self.estop_config = estop_pb2.EstopConfig(unique_id="0")
        self.estop_checked_at = 0.0
        self.estop_stopped = False
        self.command_id = 0
        self.trajectory_id: int | None = None  # the trajectory command Spot follows, if any
        self.command_ends = math.inf  # wall time the current command expires
        self.stopped_because: str | None = None
        self._done = threading.Event()
        self._watch = threading.Thread(target=self._watchdog, daemon=True)
        self._watch.start()

    def run(self, job: Callable[[], T]) -> T:
        """Run `job` on the world's thread and return what it returns."""
        return self.worker.submit(job).result()

    def close(self) -> None:
        self._done.set()
        self._watch.join()
        self.run(self.world.close)
        self.worker.shutdown()

    def stop(self, why: str) -> None:
        """Stop Spot where it is (on the world's thread)."""
        self.world.robot.command_base_velocity((0.0, 0.0, 0.0), math.inf)
        self.trajectory_id, self.command_ends, self.stopped_because = None, math.inf, why
        log.warning("serve-spot: Spot stopped: %s", why)

    def _watchdog(self) -> None:
        while not self._done.wait(WATCH_PERIOD):
            self.run(self._check)

    def _check(self) -> None:
        now = time.time()
        if self.lease is not None and now - self.retained_at > self.lease_timeout:
            self.lease = None
            self.stop("lease not retained")
        endpoint = self.estop_endpoint
        if endpoint is not None and not self.estop_stopped:
            if now - self.estop_checked_at > endpoint.timeout.ToSeconds():
                self.estop_stopped = True
                self.stop("e-stop not checked in")
        if now > self.command_ends:
            self.stop("command end time passed")

    def lease_result(self, lease: lease_pb2.Lease) -> lease_pb2.LeaseUseResult:
        """Whether `lease` (or a sub-lease of it) is the current one."""
        result = lease_pb2.LeaseUseResult(attempted_lease=lease, owner=self.lease_owner)
        current = self.lease
        if current is None:
            result.status = lease_pb2.LeaseUseResult.STATUS_REVOKED
        elif lease.resource != RESOURCE or lease.epoch != current.epoch:
            result.status = lease_pb2.LeaseUseResult.STATUS_WRONG_EPOCH
        elif not lease.sequence or lease.sequence[0] < current.sequence[0]:
            result.status = lease_pb2.LeaseUseResult.STATUS_OLDER
        elif lease.sequence[0] > current.sequence[0]:
            result.status = lease_pb2.LeaseUseResult.STATUS_INVALID_LEASE
        else:
            result.status = lease_pb2.LeaseUseResult.STATUS_OK
            result.latest_known_lease.CopyFrom(current)
        return result

    def grant(self, owner: lease_pb2.LeaseOwner) -> lease_pb2.Lease:
        sequence = 1 if self.lease is None else self.lease.sequence[0] + 1
        if self.lease is not None:
            self.stop("lease taken by another client")
        self.lease = lease_pb2.Lease(resource=RESOURCE, epoch="serve-spot", sequence=[sequence])
        self.lease.client_names.append(owner.client_name)
        self.lease_owner = owner
        self.retained_at = time.time()
        return self.lease


class Auth(auth_service_pb2_grpc.AuthServiceServicer):
    def __init__(self, state: SpotState):
        self.state = state

    def GetAuthToken(self, request, context):  # noqa: N802 (the generated servicer's name)
        account = self.state.account
        if (request.username, request.password) != (account.username, account.password):
            return auth_pb2.GetAuthTokenResponse(
                status=auth_pb2.GetAuthTokenResponse.STATUS_INVALID_LOGIN
            )
        return auth_pb2.GetAuthTokenResponse(
            status=auth_pb2.GetAuthTokenResponse.STATUS_OK, token=self.state.token
        )


class Directory(directory_service_pb2_grpc.DirectoryServiceServicer):
    def _entries(self):
        return [
            directory_pb2.ServiceEntry(name=name, type=kind, authority=API_AUTHORITY)
            for name, kind in SERVICES.items()
        ]

    def ListServiceEntries(self, request, context):  # noqa: N802
        return directory_pb2.ListServiceEntriesResponse(service_entries=self._entries())

    def GetServiceEntry(self, request, context):  # noqa: N802
        for entry in self._entries():
            if entry.name == request.service_name:
                return directory_pb2.GetServiceEntryResponse(
                    status=directory_pb2.GetServiceEntryResponse.STATUS_OK, service_entry=entry
                )
        return directory_pb2.GetServiceEntryResponse(
            status=directory_pb2.GetServiceEntryResponse.STATUS_NONEXISTENT_SERVICE
        )


class TimeSync(time_sync_service_pb2_grpc.TimeSyncServiceServicer):
    """NTP-style: the skew from the client's previous round trip (the SDK's TimeSyncEndpoint)."""

    def TimeSyncUpdate(self, request, context):  # noqa: N802
        received = time.time()
        response = time_sync_pb2.TimeSyncUpdateResponse(clock_identifier=CLOCK)
        trip = request.previous_round_trip
        if request.HasField("previous_round_trip"):
            t = [
                s.ToNanoseconds() * 1e-9
                for s in (trip.client_tx, trip.server_rx, trip.server_tx, trip.client_rx)
            ]
            skew = ((t[1] - t[0]) + (t[2] - t[3])) / 2.0
            rtt = (t[3] - t[0]) - (t[2] - t[1])
            response.state.status = time_sync_pb2.TimeSyncState.STATUS_OK
            response.state.best_estimate.clock_skew.FromNanoseconds(int(skew * 1e9))
            response.state.best_estimate.round_trip_time.FromNanoseconds(int(max(rtt, 0.0) * 1e9))
            response.state.measurement_time.CopyFrom(timestamp(received))
        else:
            response.state.status = time_sync_pb2.TimeSyncState.STATUS_MORE_SAMPLES_NEEDED
        response.header.request_received_timestamp.CopyFrom(timestamp(received))
        response.header.response_timestamp.CopyFrom(timestamp(time.time()))
        return response


class Lease(lease_service_pb2_grpc.LeaseServiceServicer):
    """One resource, "body": acquired if free, taken from its holder (who is then stopped),
    retained by the client's keepalive or revoked by the watchdog."""

    def __init__(self, state: SpotState):
        self.state = state

    def AcquireLease(self, request, context):  # noqa: N802
        if request.resource != RESOURCE:
            return lease_pb2.AcquireLeaseResponse(
                status=lease_pb2.AcquireLeaseResponse.STATUS_INVALID_RESOURCE
            )
        if self.state.lease is not None:
            return lease_pb2.AcquireLeaseResponse(
                status=lease_pb2.AcquireLeaseResponse.STATUS_RESOURCE_ALREADY_CLAIMED,
                lease_owner=self.state.lease_owner,
            )
        lease = self.state.grant(_owner(request))
        return lease_pb2.AcquireLeaseResponse(
            status=lease_pb2.AcquireLeaseResponse.STATUS_OK,
            lease=lease,
            lease_owner=self.state.lease_owner,
        )

    def TakeLease(self, request, context):  # noqa: N802
        if request.resource != RESOURCE:
            return lease_pb2.TakeLeaseResponse(
                status=lease_pb2.TakeLeaseResponse.STATUS_INVALID_RESOURCE
            )
        lease = self.state.grant(_owner(request))
        return lease_pb2.TakeLeaseResponse(
            status=lease_pb2.TakeLeaseResponse.STATUS_OK,
            lease=lease,
            lease_owner=self.state.lease_owner,
        )

    def RetainLease(self, request, context):  # noqa: N802
        result = self.state.lease_result(request.lease)
        if result.status == lease_pb2.LeaseUseResult.STATUS_OK:
            self.state.retained_at = time.time()
        return lease_pb2.RetainLeaseResponse(lease_use_result=result)

    def ReturnLease(self, request, context):  # noqa: N802
        result = self.state.lease_result(request.lease)
        if result.status != lease_pb2.LeaseUseResult.STATUS_OK:
            return lease_pb2.ReturnLeaseResponse(
                status=lease_pb2.ReturnLeaseResponse.STATUS_NOT_ACTIVE_LEASE
            )
        self.state.lease = None
        self.state.stop("lease returned")
        return lease_pb2.ReturnLeaseResponse(status=lease_pb2.ReturnLeaseResponse.STATUS_OK)

    def ListLeases(self, request, context):  # noqa: N802
        resource = lease_pb2.LeaseResource(resource=RESOURCE, lease_owner=self.state.lease_owner)
        if self.state.lease is not None:
            resource.lease.CopyFrom(self.state.lease)
        return lease_pb2.ListLeasesResponse(resources=[resource])


def _owner(request) -> lease_pb2.LeaseOwner:
    return lease_pb2.LeaseOwner(client_name=request.header.client_name)


class Estop(estop_service_pb2_grpc.EstopServiceServicer):
    """One software e-stop endpoint (EstopEndpoint.force_simple_setup). Check-ins are not held
    to the challenge (a test robot); a stop level other than NONE, or a lapse, stops Spot."""

    def __init__(self, state: SpotState):
        self.state = state

    def GetEstopConfig(self, request, context):  # noqa: N802
        return estop_pb2.GetEstopConfigResponse(active_config=self.state.estop_config)

    def SetEstopConfig(self, request, context):  # noqa: N802
        config = estop_pb2.EstopConfig()
        config.CopyFrom(request.config)
        config.unique_id = str(int(self.state.estop_config.unique_id) + 1)
        self.state.estop_config, self.state.estop_endpoint = config, None
        return estop_pb2.SetEstopConfigResponse(
            active_config=config, status=estop_pb2.SetEstopConfigResponse.STATUS_SUCCESS
        )

    def RegisterEstopEndpoint(self, request, context):  # noqa: N802
        if request.target_config_id != self.state.estop_config.unique_id:
            return estop_pb2.RegisterEstopEndpointResponse(
                status=estop_pb2.RegisterEstopEndpointResponse.STATUS_CONFIG_MISMATCH
            )
        endpoint = estop_pb2.EstopEndpoint()
        endpoint.CopyFrom(request.new_endpoint)
        endpoint.unique_id = secrets.token_hex(4)
        self.state.estop_endpoint = endpoint
        self.state.estop_checked_at, self.state.estop_stopped = time.time(), False
        return estop_pb2.RegisterEstopEndpointResponse(
            new_endpoint=endpoint, status=estop_pb2.RegisterEstopEndpointResponse.STATUS_SUCCESS
        )

    def DeregisterEstopEndpoint(self, request, context):  # noqa: N802
        self.state.estop_endpoint = None
        return estop_pb2.DeregisterEstopEndpointResponse(
            status=estop_pb2.DeregisterEstopEndpointResponse.STATUS_SUCCESS
        )

    def EstopCheckIn(self, request, context):  # noqa: N802
        endpoint = self.state.estop_endpoint
        response = estop_pb2.EstopCheckInResponse(challenge=secrets.randbits(32))
        if endpoint is None or request.endpoint.unique_id != endpoint.unique_id:
            response.status = estop_pb2.EstopCheckInResponse.STATUS_ENDPOINT_UNKNOWN
            return response
        self.state.estop_checked_at = time.time()
        if request.stop_level != estop_pb2.ESTOP_LEVEL_NONE:
            self.state.estop_stopped = True
            self.state.stop("e-stop at a stop level")
        else:
            self.state.estop_stopped = False
        response.status = estop_pb2.EstopCheckInResponse.STATUS_OK
        return response

    def GetEstopSystemStatus(self, request, context):  # noqa: N802
        level = (
            estop_pb2.ESTOP_LEVEL_CUT if self.state.estop_stopped else estop_pb2.ESTOP_LEVEL_NONE
        )
        status = estop_pb2.EstopSystemStatus(stop_level=level)
        if self.state.estop_endpoint is not None:
            status.endpoints.add(endpoint=self.state.estop_endpoint, stop_level=level)
        return estop_pb2.GetEstopSystemStatusResponse(status=status)


class RobotState(robot_state_service_pb2_grpc.RobotStateServiceServicer):
    """Odometry as a Spot reports it: odom -> body (6-DoF, with the gait's sway) and odom ->
    flat_body (the planar pose goals are given in) in the kinematic state's snapshot."""

    def __init__(self, state: SpotState):
        self.state = state

    def GetRobotState(self, request, context):  # noqa: N802
        robot = self.state.world.robot
        base, velocity = robot.base_pose(), robot.base_velocity_odom()
        kinematic = robot_state_pb2.KinematicState(
            acquisition_timestamp=timestamp(time.time()),
            transforms_snapshot=snapshot({BODY: robot.body_pose(), FLAT_BODY: base.to_pose(0.0)}),
        )
        kinematic.velocity_of_body_in_odom.linear.x = float(velocity[0])
        kinematic.velocity_of_body_in_odom.linear.y = float(velocity[1])
        kinematic.velocity_of_body_in_odom.angular.z = float(velocity[2])
        power = robot_state_pb2.PowerState(
            motor_power_state=robot_state_pb2.PowerState.MOTOR_POWER_STATE_ON
        )
        return robot_state_pb2.RobotStateResponse(
            robot_state=robot_state_pb2.RobotState(kinematic_state=kinematic, power_state=power)
        )


class RobotCommand(robot_command_service_pb2_grpc.RobotCommandServiceServicer):
    """Mobility commands into the simulated base's one error model: an SE2 trajectory's last
    point in odom, a body velocity until its end time, a stop. The lease must be current."""

    def __init__(self, state: SpotState):
        self.state = state

    def RobotCommand(self, request, context):  # noqa: N802
        response = robot_command_pb2.RobotCommandResponse
        state = self.state
        result = state.lease_result(request.lease)
        if result.status != lease_pb2.LeaseUseResult.STATUS_OK:
            return response(lease_use_result=result, status=response.STATUS_UNKNOWN)
        if state.estop_endpoint is None or state.estop_stopped:
            return response(
                lease_use_result=result,
                status=response.STATUS_INVALID_REQUEST,
                message="e-stopped: register an e-stop endpoint and keep it checked in",
            )
        command = request.command
        now = time.time()
        state.command_id += 1
        if command.HasField("full_body_command") and command.full_body_command.HasField(
            "stop_request"
        ):
            state.stop("stop command")
            state.stopped_because = None
            return response(
                lease_use_result=result,
                status=response.STATUS_OK,
                robot_command_id=state.command_id,
            )
        mobility = command.synchronized_command.mobility_command
        robot = state.world.robot
        if mobility.HasField("se2_trajectory_request"):
            goal = mobility.se2_trajectory_request
            if goal.se2_frame_name != "odom" or not goal.trajectory.points:
                return response(
                    lease_use_result=result,
                    status=response.STATUS_UNKNOWN_FRAME,
                    message="goals are SE2 trajectories in the odom frame",
                )
            ends = goal.end_time.ToNanoseconds() * 1e-9
            if ends <= now:
                return response(lease_use_result=result, status=response.STATUS_EXPIRED)
            pose = goal.trajectory.points[-1].pose
            robot.command_base_goal(SE2(pose.position.x, pose.position.y, pose.angle))
            state.trajectory_id, state.command_ends = state.command_id, ends
        elif mobility.HasField("se2_velocity_request"):
            request_velocity = mobility.se2_velocity_request
            ends = request_velocity.end_time.ToNanoseconds() * 1e-9
            if ends <= now:
                return response(lease_use_result=result, status=response.STATUS_EXPIRED)
            v = request_velocity.velocity
            # held until its end time on the wall clock, as the simulated clock runs
            robot.command_base_velocity((v.linear.x, v.linear.y, v.angular), ends - now)
            state.trajectory_id, state.command_ends = None, math.inf
        else:
            return response(
                lease_use_result=result,
                status=response.STATUS_UNSUPPORTED,
                message="serve-spot takes SE2 trajectories, SE2 velocities and stops",
            )
        state.stopped_because = None
        return response(
            lease_use_result=result,
            status=response.STATUS_OK,
            robot_command_id=state.command_id,
        )

    def RobotCommandFeedback(self, request, context):  # noqa: N802
        state = self.state
        response = robot_command_pb2.RobotCommandFeedbackResponse()
        mobility = response.feedback.synchronized_feedback.mobility_command_feedback
        status = basic_command_pb2.RobotCommandFeedbackStatus
        if request.robot_command_id != state.trajectory_id:
            mobility.status = status.STATUS_COMMAND_OVERRIDDEN
            return response
        ours = state.world.robot.base_status()
        mobility.status = status.STATUS_PROCESSING
        trajectory = mobility.se2_trajectory_feedback
        trajectory.status = STATUS_OF.get(
            ours, basic_command_pb2.SE2TrajectoryCommand.Feedback.STATUS_STOPPED
        )
        return response


class Image(image_service_pb2_grpc.ImageServiceServicer):
    """Spot's front cameras, rendered when asked, at the simulated clock's now."""

    def __init__(self, state: SpotState):
        self.state = state

    def ListImageSources(self, request, context):  # noqa: N802
        return image_pb2.ListImageSourcesResponse(
            image_sources=[
                image_pb2.ImageSource(name=name) for camera in FRONT for name in SOURCES[camera]
            ]
        )

    def GetImage(self, request, context):  # noqa: N802
        wanted = [r.image_source_name for r in request.image_requests]
        response = image_pb2.GetImageResponse()
        for camera in FRONT:
            names = SOURCES[camera]
            if not any(name in wanted for name in names):
                continue
            frame = self.state.world.capture(camera)
            for reply in frame_responses(frame, time.time()):
                if reply.source.name in wanted:
                    response.image_responses.append(reply)
        unknown = set(wanted) - {r.source.name for r in response.image_responses}
        for name in sorted(unknown):
            response.image_responses.add(
                source=image_pb2.ImageSource(name=name),
                status=image_pb2.ImageResponse.STATUS_UNKNOWN_CAMERA,
            )
        return response


class _Gate(grpc.ServerInterceptor):
    """Every service but auth needs the token that auth handed out (the SDK sends it as a
    bearer token in each call's metadata); every Spot response carries the header the SDK
    checks (CODE_OK, the request's header echoed, when it was received and answered)."""

    def __init__(self, state: SpotState):
        self.state = state
        self.expected = ("authorization", f"Bearer {state.token}")

        def refuse(request, context):
            context.abort(grpc.StatusCode.UNAUTHENTICATED, "no valid user token")

        self.refusal = grpc.unary_unary_rpc_method_handler(refuse)

    def intercept_service(self, continuation, details):
        if not (
            details.method.startswith("/bosdyn.api.AuthService/")
            or self.expected in tuple(details.invocation_metadata)
        ):
            return self.refusal
        handler = continuation(details)
        if handler is None:
            return handler
        inner = handler.unary_unary
        spot = details.method.startswith("/bosdyn.api.")

        def answer(request, context):
            received = time.time()
            response = self.state.run(lambda: inner(request, context))
            if not spot:
                return response
            header = response.header
            header.request_header.CopyFrom(request.header)
            if not header.HasField("request_received_timestamp"):
                header.request_received_timestamp.CopyFrom(timestamp(received))
                header.response_timestamp.CopyFrom(timestamp(time.time()))
            header.error.code = header_pb2.CommonError.CODE_OK
            return response

        return grpc.unary_unary_rpc_method_handler(
            answer,
            request_deserializer=handler.request_deserializer,
            response_serializer=handler.response_serializer,
        )


@dataclass
class SpotServer:
    """A running serve-spot: its port, the certificate clients load, its state (for tests)."""

    server: grpc.Server
    port: int
    certificate: bytes
    state: SpotState

    def stop(self) -> None:
        self.server.stop(grace=None)
        self.state.close()


MAX_MESSAGE = 64 * 1024 * 1024  # bytes: a wrist frame (1280 x 720 RGB + depth) with room


def serve(
    scene: SceneConfig,
    account: Account,
    *,
    port: int = 0,
    host: str = "127.0.0.1",
    lease_timeout: float = LEASE_TIMEOUT,
    workers: int = 8,
) -> SpotServer:
    """Start serving `scene`'s world on `host:port` (0: any free port); returns once listening."""
    from spotgrasp.spot.tls import make_certificate

    state = SpotState(scene, account, lease_timeout=lease_timeout)
    certificate, key = make_certificate(AUTHORITIES)
    options = [
        ("grpc.max_receive_message_length", MAX_MESSAGE),
        ("grpc.max_send_message_length", MAX_MESSAGE),
    ]
    server = grpc.server(
        futures.ThreadPoolExecutor(max_workers=workers),
        interceptors=[_Gate(state)],
        options=options,
    )
    auth_service_pb2_grpc.add_AuthServiceServicer_to_server(Auth(state), server)
    directory_service_pb2_grpc.add_DirectoryServiceServicer_to_server(Directory(), server)
    time_sync_service_pb2_grpc.add_TimeSyncServiceServicer_to_server(TimeSync(), server)
    lease_service_pb2_grpc.add_LeaseServiceServicer_to_server(Lease(state), server)
    estop_service_pb2_grpc.add_EstopServiceServicer_to_server(Estop(state), server)
    robot_state_service_pb2_grpc.add_RobotStateServiceServicer_to_server(RobotState(state), server)
    robot_command_service_pb2_grpc.add_RobotCommandServiceServicer_to_server(
        RobotCommand(state), server
    )
    image_service_pb2_grpc.add_ImageServiceServicer_to_server(Image(state), server)
    server.add_generic_rpc_handlers((SimulatorService(state.world, time.time).handler(),))
    credentials = grpc.ssl_server_credentials([(key, certificate)])
    bound = server.add_secure_port(f"{host}:{port}", credentials)
    if bound == 0:
        raise OSError(f"serve-spot: cannot listen on {host}:{port}")
    server.start()
    log.info("serve-spot: listening on %s:%d", host, bound)
    return SpotServer(server, bound, certificate, state)
