"""What Spot does, as gRPC services over a served simulation, on bosdyn-api's generated
servicers: robot state, robot command and image. Every call runs on the world's thread
(server.py's gate sends it there). Who may command it (auth, directory, time sync, lease,
e-stop) is access_services.py's."""

from __future__ import annotations

import math
import time

from bosdyn.api import (
    basic_command_pb2,
    image_pb2,
    image_service_pb2_grpc,
    lease_pb2,
    robot_command_pb2,
    robot_command_service_pb2_grpc,
    robot_state_pb2,
    robot_state_service_pb2_grpc,
)
from bosdyn.api.spot import robot_command_pb2 as spot_command_pb2

from spotgrasp.geometry import SE2
from spotgrasp.robot import DEFAULT_BASE_LIMITS, BaseStatus, CameraName
from spotgrasp.spot.convert import BODY, FLAT_BODY, SOURCES, frame_responses, snapshot, timestamp
from spotgrasp.spot.state import SpotState

SPEED_TOLERANCE = 1e-6  # m/s, rad/s: a limit equal to the modelled one, written as a float
# Our statuses as Spot's SE2 trajectory feedback (5.x names, FACTS §7); IDLE is no trajectory
STATUS_OF = {
    BaseStatus.GOING: basic_command_pb2.SE2TrajectoryCommand.Feedback.STATUS_IN_PROGRESS,
    BaseStatus.NEAR: basic_command_pb2.SE2TrajectoryCommand.Feedback.STATUS_STOPPING,
    BaseStatus.AT: basic_command_pb2.SE2TrajectoryCommand.Feedback.STATUS_STOPPED,
}
FRONT: tuple[CameraName, ...] = ("spot_left", "spot_right")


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
        state.after_fault("command", "robot_command")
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
