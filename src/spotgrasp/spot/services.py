"""Spot's gRPC services over a served simulation, on bosdyn-api's generated servicers: auth (a
test account), directory, time sync, lease, e-stop, robot state, robot command and image. Every
call runs on the world's thread (server.py's gate sends it there)."""

from __future__ import annotations

import math
import secrets
import time

from bosdyn.api import (
    auth_pb2,
    auth_service_pb2_grpc,
    basic_command_pb2,
    directory_pb2,
    directory_service_pb2_grpc,
    estop_pb2,
    estop_service_pb2_grpc,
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
from bosdyn.api.spot import robot_command_pb2 as spot_command_pb2

from spotgrasp.geometry import SE2
from spotgrasp.robot import DEFAULT_BASE_LIMITS, BaseStatus, CameraName
from spotgrasp.spot.convert import BODY, FLAT_BODY, SOURCES, frame_responses, snapshot, timestamp
from spotgrasp.spot.state import RESOURCE, SpotState

API_AUTHORITY = "api.spot.robot"  # where the SDK's Robot expects the directory (robot.py)
SPEED_TOLERANCE = 1e-6  # m/s, rad/s: a limit equal to the modelled one, written as a float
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


def _slower_than_modelled(mobility) -> bool:
    """The command asks for velocity limits below the ones the simulated base walks at (its
    error model was measured at them; lower limits are not modelled)."""
    params = spot_command_pb2.MobilityParams()
    if not mobility.HasField("params") or not mobility.params.Unpack(params):
        return False
    if not params.HasField("vel_limit"):
        return False
    top, limits = params.vel_limit.max_vel, DEFAULT_BASE_LIMITS
    wanted = (top.linear.x, abs(top.linear.y), abs(top.angular))
    modelled = (limits.forward, limits.sideways, limits.turn)
    return any(w < m - SPEED_TOLERANCE for w, m in zip(wanted, modelled, strict=True))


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
            if _slower_than_modelled(mobility):
                return response(
                    lease_use_result=result,
                    status=response.STATUS_UNSUPPORTED,
                    message="serve-spot walks at Spot's default velocity limits only",
                )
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
