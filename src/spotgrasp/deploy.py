"""A strategy on a Spot reached through its SDK: `spotgrasp grasp-dynamic --spot HOST:PORT`.
Against serve-spot the arm, the clock and the judge come from the simulator's own service; no
recording (the world is in the other process)."""

from __future__ import annotations

from spotgrasp.config import SceneConfig
from spotgrasp.perception.types import DetectFn
from spotgrasp.planning.base import STANDOFF
from spotgrasp.record import Recorder
from spotgrasp.spot.backend import RoundTrips, SpotAddress
from spotgrasp.spot.session import served_robot
from spotgrasp.strategies.drive import drive_dynamic_grasp
from spotgrasp.strategies.session import DynamicGraspResult
from spotgrasp.tasks.run_log import UNRECORDED


def grasp_over_spot(
    address: SpotAddress,
    scene: SceneConfig,
    *,
    strategy: str,
    detect: DetectFn,
    generator: str = "pose_aware",
    standoff: float = STANDOFF,
    account: tuple[str, str] | None = None,
    round_trips: RoundTrips | None = None,
) -> DynamicGraspResult:
    """Connect (as `account`, by default BOSDYN_CLIENT_USERNAME / BOSDYN_CLIENT_PASSWORD), run
    one strategy, stop Spot and return the lease; `round_trips` times every call."""
    with served_robot(address, scene, account=account, round_trips=round_trips) as (robot, judge):
        return drive_dynamic_grasp(
            robot,
            scene=scene,
            judge=judge,
            run_log=UNRECORDED,
            strategy=strategy,
            detect=detect,
            recorder=Recorder.disabled(),
            generator=generator,
            standoff=standoff,
        )
