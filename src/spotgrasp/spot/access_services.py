"""Spot's gRPC services that say who may command it, over a served simulation, on bosdyn-api's
generated servicers: auth (a test account), directory, time sync, lease and e-stop. Every call
runs on the world's thread (server.py's gate sends it there). What Spot does is services.py's."""

from __future__ import annotations

import secrets
import time

from bosdyn.api import (
    auth_pb2,
    auth_service_pb2_grpc,
    directory_pb2,
    directory_service_pb2_grpc,
    estop_pb2,
    estop_service_pb2_grpc,
    lease_pb2,
    lease_service_pb2_grpc,
    time_sync_pb2,
    time_sync_service_pb2_grpc,
)

from spotgrasp.spot.convert import timestamp
from spotgrasp.spot.state import RESOURCE, SpotState

API_AUTHORITY = "api.spot.robot"  # where the SDK's Robot expects the directory (robot.py)
CLOCK = "spotgrasp-serve-spot"  # the time-sync clock identifier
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
