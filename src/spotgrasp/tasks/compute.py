"""What the robot's computers charge on the simulated clock (DESIGN §6: nothing is free).

On the real robot (the report, §3.3-3.4) a Jetson Xavier NX detects and localises, Spot CORE
chooses grasps, plans and commands, and ROS carries messages between them, to Spot and to the
Kinova. A result is usable only after its latency, and physics runs on meanwhile under the last
commands. The scene's `compute` key picks the profile:

- `onboard` (default): the fixed latencies below, so a seed replays on any machine load;
- `none`: nothing charged (the clock of the runs before this model, for comparison);
- `measured`: the wall time each computation took on this machine (commands, which cross no
  computation here, keep onboard's latencies); it varies with the host's load.

`scale` multiplies every charge (the sensitivity sweep's 2x onboard).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, fields
from typing import Literal

from spotgrasp.config import ComputeConfig

log = logging.getLogger(__name__)

Link = Literal["spot", "arm"]


@dataclass(frozen=True)
class Latencies:
    """Seconds each result costs. Each field says where its number comes from."""

    # One detector pass over one camera frame: the report's detector ran at 24 FPS on the
    # Jetson (§5.1). Ours measures ~30 ms a wrist and ~55 ms a Spot frame on one core of this
    # machine's CPU (README, `bench detection`); the Jetson runs it on its GPU, as the report's.
    detection: float = 1.0 / 24.0
    # Localising one frame's box and fusing it (depth points, the 36-yaw shape fit): ~12 ms
    # measured here (`profile: measured`, median of a continuous run on configs/scene.yaml),
    # x2 for the Jetson's ARM cores against this x86 server core (an estimate).
    localisation: float = 0.025
    # One ROS message between the Jetson and Spot CORE (estimate: a local Ethernet hop with
    # serialisation, a few ms).
    hop: float = 0.005
    # Choosing a grasp (candidates, IK searches, straight approach and lift): ~25 ms measured
    # here; Spot CORE's Intel i5 is taken as fast as this core (an estimate).
    grasp_choice: float = 0.025
    # Finding a base goal from which a grasp is feasible (`reachable_goal`, up to 5 stand-offs,
    # each a grasp search): ~30 ms measured here, on Spot CORE as here (an estimate).
    base_goal: float = 0.03
    # One 60 Hz servo tick's IK and collision checks: ~1.5 ms measured here (as here).
    servo_ik: float = 0.0015
    # One collision check of the arm in the planning scene, what OMPL's search is charged per
    # state it checks: 40-80 us measured here (FACTS §4), on Spot CORE as here (an estimate).
    collision_check: float = 60e-6
    # A command from Spot CORE reaching Spot's locomotion (gRPC RobotCommand on the payload
    # network; estimate: a typical round trip of a few tens of ms).
    spot_command: float = 0.05
    # A command from Spot CORE reaching the Kinova (ROS, then the Kortex API over Ethernet;
    # estimate: about 10 ms).
    arm_command: float = 0.01


ONBOARD = Latencies()
FREE = Latencies(**{f.name: 0.0 for f in fields(Latencies)})


class ComputeClock:
    """Turns computations into simulated seconds under the scene's compute profile."""

    def __init__(self, config: ComputeConfig):
        self.profile = config.profile
        self.scale = config.scale
        self.latencies = FREE if config.profile == "none" else ONBOARD

    def cost(self, result: str, started: float, *, count: float = 1.0) -> float:
        """Seconds that `count` results of kind `result` (a `Latencies` field) cost, begun at
        wall time `started` (time.perf_counter()): onboard's latency, or the wall time."""
        if self.profile == "measured":
            seconds = (time.perf_counter() - started) * self.scale
        else:
            seconds = getattr(self.latencies, result) * count * self.scale
        log.debug("compute: %s x%g costs %.1f ms", result, count, 1e3 * seconds)
        return seconds

    def look(self, started: float, *, frames: int, passes: int) -> float:
        """One look: `passes` detector passes over `frames` frames, each localised and fused,
        then one message to Spot CORE."""
        if self.profile == "measured":
            return self.cost("detection", started) + self.command("hop")
        latencies = self.latencies
        seconds = passes * latencies.detection + frames * latencies.localisation + latencies.hop
        return seconds * self.scale

    def plan(self, started: float, *, checks: int) -> float:
        """A grasp choice and an OMPL search that checked `checks` states."""
        if self.profile == "measured":
            return self.cost("grasp_choice", started)
        return self.cost("grasp_choice", started) + self.cost(
            "collision_check", started, count=checks
        )

    def command(self, link: Link | Literal["hop"]) -> float:
        """Seconds a message takes to reach Spot or the arm (or to cross the ROS hop)."""
        name = "hop" if link == "hop" else f"{link}_command"
        latencies = FREE if self.profile == "none" else ONBOARD
        return getattr(latencies, name) * self.scale
