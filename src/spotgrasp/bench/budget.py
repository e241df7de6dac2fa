"""A trial's time budget (issue 35): the least time any strategy could grasp its scene's bear in,
from the true positions and the robot's limits, so a grasp time reads as a multiple of it.

The bound adds three parts, each no longer than the real one:

- the walk: from where Spot stands to the nearest point from which the arm's tool frame reaches
  a top-down grasp at the top of the bear, of a moving bear anywhere on its path (the arm's
  reach from its shoulder, planning's REACH, at the height drop from the standing shoulder to
  the bear's top), straight, at Spot's speed and acceleration limits, turning free;
- the close: the pads sinking into the plush (every part of the bear is wider than the
  gripper's stroke: the fingers meet it at once, sim/objects.py) at the fingers' speed;
- the lift: the judge's 0.10 m at the lift's tool speed.

The first look's latency, the descent and every acceleration of the arm are left out: a bound,
not a model. Truth is read here for scoring only, as the judge reads it.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from spotgrasp.config import SceneConfig
from spotgrasp.geometry import SE2, segment_distance
from spotgrasp.planning import ik
from spotgrasp.planning.base import walk_time
from spotgrasp.planning.grasp_plan import REACH
from spotgrasp.planning.pace import LIFT_SPEED
from spotgrasp.robot import DEFAULT_BASE_LIMITS, load_arm_chain
from spotgrasp.sim.robot import FINGER_SPEED
from spotgrasp.verdict import LIFT_SUCCESS

BEAR_HEIGHT = 0.24  # m at scale 1 (FACTS §3)
PAD_SINK = 0.01  # m each pad sinks into the plush under the grip (sim/objects.py's estimate)


@dataclass(frozen=True)
class Budget:
    """The least time of a grasp, by part (s), and the walk it includes (m)."""

    walk_m: float
    walk_s: float
    close_s: float
    lift_s: float

    @property
    def total_s(self) -> float:
        return self.walk_s + self.close_s + self.lift_s


@functools.cache
def arm_reach(grasp_height: float) -> float:
    """How far from Spot's centre (m, on the floor) the tool frame can be at `grasp_height`
    above the floor, reaching straight ahead from the standing shoulder."""
    chain = load_arm_chain()
    shoulder = ik.forward_frames(chain, np.zeros(7))[0][1][:3, 3]
    drop = chain.body_height + shoulder[2] - grasp_height
    return float(shoulder[0] + math.sqrt(max(REACH**2 - drop**2, 0.0)))


def lower_bound(scene: SceneConfig) -> Budget:
    """The budget of `scene`'s grasp, from Spot's start and the target's true position (for a
    moving target, the nearest point of its path)."""
    target, start = scene.target_object, scene.robot.base
    spot, bear = np.array([start.x, start.y]), np.array([target.x, target.y])
    path_end = bear
    if target.motion is not None:
        path_end = bear + np.array(target.motion.velocity) * target.motion.duration_s
    distance = segment_distance(spot, bear, path_end)
    walk = max(distance - arm_reach(BEAR_HEIGHT * target.scale), 0.0)
    limits = DEFAULT_BASE_LIMITS
    return Budget(
        walk_m=walk,
        walk_s=walk_time(SE2(0.0, 0.0, 0.0), SE2(walk, 0.0, 0.0), limits),
        close_s=PAD_SINK / FINGER_SPEED,
        lift_s=LIFT_SUCCESS / LIFT_SPEED,
    )
