"""What a served Spot holds between calls (spotgrasp serve-spot): the world, on a thread of its
own, the test account and its token, the lease, the e-stop endpoint, the current command; and
the watchdog that stops Spot, as a real one stops, when the lease is not retained or the e-stop
not checked in within their timeouts, or a command's end time has passed."""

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

from bosdyn.api import estop_pb2, lease_pb2

from spotgrasp.config import SceneConfig
from spotgrasp.sim.world import World

log = logging.getLogger(__name__)

RESOURCE = "body"  # the lease resource that commands the base
# s without a RetainLease before the lease is revoked: ten of the client's 1 s retains, so a
# loaded machine (its keepalive thread starved for seconds) does not lose it
LEASE_TIMEOUT = 10.0
WATCH_PERIOD = 0.1  # s between the watchdog's checks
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

    def __init__(
        self,
        scene: SceneConfig,
        account: Account,
        *,
        lease_timeout: float,
        on_event: Callable[[dict], None] = lambda event: None,
    ):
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
        self.stops: list[str] = []  # why Spot was stopped, each time, in order
        # a link fault (spotgrasp/faults.py): what follows it is told to `on_event`; `cut`
        # stops serving (set by the server)
        self.on_event = on_event
        self.cut: Callable[[], None] = lambda: None
        self.faulted_at: float | None = None  # wall time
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
        self.trajectory_id, self.command_ends = None, math.inf
        self.stops.append(why)
        self.after_fault("stopped", why)
        log.warning("serve-spot: Spot stopped: %s", why)

    def after_step(self) -> None:
        """Enact the scene's link fault when it is due (on the world's thread): another client
        takes the lease (and stops Spot), or the connection is cut (Spot walks on as last told
        until its e-stop or the command's end time stops it, as a real one would)."""
        name = self.world.faults.link_fault_due(self.world.time)
        if name is None:
            return
        self.faulted_at = time.time()
        self.after_fault("fault", name)
        log.warning("serve-spot: fault on purpose: %s", name)
        if name == "lease_taken":
            self.grant(lease_pb2.LeaseOwner(client_name="operator", user_name="fault"))
        else:
            self.cut()

    def after_fault(self, kind: str, what: str) -> None:
        """Tell `on_event` what happened, once a link fault has struck."""
        if self.faulted_at is not None:
            self.on_event(
                {kind: what, "wall_time": time.time(), "sim_time": round(self.world.time, 4)}
            )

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
        """Whether `lease` (or a sub-lease of it) is the current one. The result names the
        current lease whatever its status, as the SDK's own servers do: a client refused for
        holding an older lease reads it (without it, bosdyn-client 5.2 raised ValueError
        instead of a lease error once in 80 lease-taken trials)."""
        result = lease_pb2.LeaseUseResult(attempted_lease=lease, owner=self.lease_owner)
        current = self.lease
        if current is not None:
            result.latest_known_lease.CopyFrom(current)
            result.previous_lease.CopyFrom(current)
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
