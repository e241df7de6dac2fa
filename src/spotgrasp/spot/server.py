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
import time
from collections.abc import Callable
from concurrent import futures
from dataclasses import dataclass

import grpc
from bosdyn.api import (
    auth_service_pb2_grpc,
    directory_service_pb2_grpc,
    estop_service_pb2_grpc,
    header_pb2,
    image_service_pb2_grpc,
    lease_service_pb2_grpc,
    robot_command_service_pb2_grpc,
    robot_state_service_pb2_grpc,
    time_sync_service_pb2_grpc,
)

from spotgrasp.config import SceneConfig
from spotgrasp.spot.access_services import API_AUTHORITY, Auth, Directory, Estop, Lease, TimeSync
from spotgrasp.spot.convert import timestamp
from spotgrasp.spot.services import Image, RobotCommand, RobotState
from spotgrasp.spot.simulator import SimulatorService
from spotgrasp.spot.state import LEASE_TIMEOUT, Account, SpotState

__all__ = ["API_AUTHORITY", "Account", "SpotServer", "serve"]

log = logging.getLogger(__name__)

AUTHORITIES = ("auth.spot.robot", API_AUTHORITY)  # the certificate's names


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
    on_event: Callable[[dict], None] = lambda event: None,
) -> SpotServer:
    """Start serving `scene`'s world on `host:port` (0: any free port); returns once listening.
    `on_event` hears what happens once a link fault of the scene's has struck (the fault, Spot
    stopped, a command received)."""
    from spotgrasp.spot.tls import make_certificate

    state = SpotState(scene, account, lease_timeout=lease_timeout, on_event=on_event)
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
    simulator = SimulatorService(state.world, time.time, after_step=state.after_step)
    server.add_generic_rpc_handlers((simulator.handler(),))
    state.cut = lambda: server.stop(grace=0)
    credentials = grpc.ssl_server_credentials([(key, certificate)])
    bound = server.add_secure_port(f"{host}:{port}", credentials)
    if bound == 0:
        raise OSError(f"serve-spot: cannot listen on {host}:{port}")
    server.start()
    log.info("serve-spot: listening on %s:%d", host, bound)
    return SpotServer(server, bound, certificate, state)
