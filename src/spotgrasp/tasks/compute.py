"""What the robot's computers charge on the simulated clock (DESIGN §6: nothing is free).

On the real robot (the report, §3.3-3.4) a Jetson Xavier NX detects and localises, Spot CORE
chooses grasps, plans and commands, and ROS carries messages between them, to Spot and to the
Kinova. A result is usable only after its latency, and physics runs on meanwhile under the last
commands. The scene's `compute` key picks the profile:

- `onboard` (default): the fixed latencies below, so a seed replays on any machine load;
- `none`: nothing charged (the clock of the runs before this model, for comparison);
- `measured`: the wall time each computation took on this machine (commands, which cross no
  computation here, keep onboard's latencies); it varies with the host's load, and the first
  look of a run also pays for loading the detector.

`scale` multiplies every charge (the sensitivity sweep's 2x onboard), and a latency spike's
factor every charge made within it (a fault on purpose: spotgrasp/faults.py).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Literal, TypeVar

from spotgrasp.config import ComputeConfig
from spotgrasp.planning.work import Work

log = logging.getLogger(__name__)

Link = Literal["spot", "arm"]
Result = TypeVar("Result")
# What one unit of a search's work costs, in microseconds of CPU time on one core here: the
# medians of 5 rounds of scripts/unit_costs.py on a quiet 2-core machine (rounds within 2 %).
IK_ITERATION_US = 110.0
COLLISION_CHECK_US = 89.0


@dataclass(frozen=True)
class Latencies:
    """Seconds each result costs. Each field says where its number comes from."""

    # One detector pass over one camera frame: the report's detector ran at 24 FPS on the
    # Jetson (§5.1), on its GPU. Ours takes ~28 ms a wrist and ~54 ms a Spot frame on one core
    # of this machine's CPU (docs/perception.md, Detection; 36-60 ms of CPU time when measured for
    # this under others' load): the report's on-robot rate is the one to charge.
    detection: float = 1.0 / 24.0
    # Localising one frame's box (depth points, the 36-yaw shape fit near): a median 42 ms of
    # CPU time per frame here (`profile: measured` on configs/scene.yaml, continuous and
    # sequential, 25 frames; p90 180 ms). The Jetson's ARM cores are taken as fast as this
    # x86 core: an estimate, and optimistic (the sweep's 2x covers a slower one).
    localisation: float = 0.04
    # Localising one more object (another class than the target's: no shape fit) in a frame
    # whose depth is already registered for the target: a median 3.0 ms of CPU time here (p90
    # 3.3 ms; 36 duck, mug and box boxes in the wrist views of configs/clutter.yaml, scene.yaml
    # and box_beside_bear.yaml), against 58 ms with its own registration. Jetson as this core.
    other_localisation: float = 0.003
    # Mapping one frame's depth for unnamed things (perception/maps/unknown.py: registration, the
    # floor test and the grid; the registration is the localisation's): a median 25-31 ms of
    # CPU time here (6 wrist frames each of scene.yaml, box_on_the_way.yaml and clutter.yaml,
    # under another run's load), the Jetson as this core.
    depth_map: float = 0.025
    # One ROS message between the Jetson and Spot CORE with a look's result (estimate: a local
    # Ethernet hop with serialisation, a few ms).
    hop: float = 0.005
    # One damped-least-squares IK iteration (planning/ik.py `dls_step`: forward kinematics,
    # the Jacobian, a 6x6 solve), the unit of every search's IK (grasp choices, base goals,
    # hovers, planned ways, the descent check): IK_ITERATION_US above, measured here; Spot
    # CORE's Intel i5 is taken as fast as this core (an estimate).
    ik_iteration: float = IK_ITERATION_US * 1e-6
    # One 60 Hz servo tick's IK and collision checks: a median 1.6 ms (p90 2.3 ms) of CPU time
    # here (400 ticks, as above), Spot CORE as this core.
    servo_ik: float = 0.002
    # One collision check of the arm in the planning scene, charged per state a search checks
    # (IK solutions, straight-line states, OMPL's): COLLISION_CHECK_US above, measured here
    # (FACTS §4 gives 40-80 us), Spot CORE as this core.
    collision_check: float = COLLISION_CHECK_US * 1e-6
    # A command from Spot CORE reaching Spot's locomotion: a gRPC RobotCommand over the payload
    # network (estimate: a typical local gRPC round trip, a few tens of ms).
    spot_command: float = 0.05
    # A command from Spot CORE reaching the Kinova: a ROS message, then the Kortex API over
    # Ethernet (estimate: about 10 ms).
    arm_command: float = 0.01


ONBOARD = Latencies()
FREE = Latencies(**{f.name: 0.0 for f in fields(Latencies)})


class ComputeClock:
    """Turns computations into simulated seconds under the scene's compute profile."""

    def __init__(self, config: ComputeConfig, *, spike: Callable[[], float] = lambda: 1.0):
        self.profile = config.profile
        self.scale = config.scale
        self.spike = spike  # how many times dearer computing is now (a latency spike's fault)
        self.latencies = FREE if config.profile == "none" else ONBOARD

    @property
    def factor(self) -> float:
        """What multiplies a charge made now: the scene's scale, times any spike."""
        return self.scale * self.spike()

    def cost(self, result: str, *, wall: float, count: float = 1.0) -> float:
        """Seconds that `count` results of kind `result` (a `Latencies` field) cost, which took
        `wall` seconds here: onboard's latency, or the wall time."""
        if self.profile == "measured":
            seconds = wall * self.factor
        else:
            seconds = getattr(self.latencies, result) * count * self.factor
        log.debug("compute: %s x%g costs %.1f ms", result, count, 1e3 * seconds)
        return seconds

    def look(
        self, *, wall: float, frames: int, passes: int, boxes: int = 0, maps: int = 0
    ) -> float:
        """One look: `passes` detector passes over `frames` frames, each localised and fused,
        `boxes` other objects localised in them and `maps` frames' depth mapped for unnamed
        things (`wall` seconds here), then one message to Spot CORE."""
        if self.profile == "measured":
            return self.cost("detection", wall=wall) + self.command("hop")
        latencies = self.latencies
        seconds = (
            passes * latencies.detection
            + frames * latencies.localisation
            + boxes * latencies.other_localisation
            + maps * latencies.depth_map
            + latencies.hop
        )
        return seconds * self.factor

    def search(self, work: Work, *, wall: float) -> float:
        """A search that did `work` (IK iterations, collision checks), in `wall` seconds here:
        each unit at its cost, so a search that found nothing pays for all it tried."""
        if self.profile == "measured":
            return wall * self.factor
        latencies = self.latencies
        seconds = (
            work.ik_iterations * latencies.ik_iteration
            + work.collision_checks * latencies.collision_check
        )
        seconds *= self.factor
        log.debug("compute: search of %s costs %.1f ms", work, 1e3 * seconds)
        return seconds

    def run_search(self, work: Work, search: Callable[[], Result]) -> tuple[Result, float]:
        """Run `search`, which tallies its work in `work`: its result and what it costs."""
        before, started = work.snapshot(), time.perf_counter()
        result = search()
        return result, self.search(work.since(before), wall=time.perf_counter() - started)

    def command(self, link: Link | Literal["hop"]) -> float:
        """Seconds a message takes to reach Spot or the arm (or to cross the ROS hop)."""
        name = "hop" if link == "hop" else f"{link}_command"
        latencies = FREE if self.profile == "none" else ONBOARD
        return getattr(latencies, name) * self.factor
