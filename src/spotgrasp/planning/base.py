"""Where Spot should stop to grasp: the report's proximity rule with a stand-off that fits the arm.

The report walks along the ray from Spot to the object and stops 1.8 m short, heading
atan2(y, x) + 0.2 rad (FACTS §5). With our arm the pose-aware grasp reaches the bear best when
its centre is ~0.85 m from Spot's centre (bench/results/stationary_grasp_map.md), so that is
the default stand-off; the heading offset is kept as a parameter, zero by default, since the
grasp does not need the front-left camera to see the object.
"""

from __future__ import annotations

import math

import numpy as np

from spotgrasp.geometry import SE2

STANDOFF = 0.85  # m from Spot's centre to the object: inside the arm's top-down reach (FACTS §5)


def base_goal(
    base: SE2, object_xy: np.ndarray, *, standoff: float = STANDOFF, heading_offset: float = 0.0
) -> SE2:
    """Stop `standoff` short of the object on the ray from Spot, facing it."""
    dx, dy = float(object_xy[0] - base.x), float(object_xy[1] - base.y)
    distance = math.hypot(dx, dy)
    heading = math.atan2(dy, dx)
    travel = max(distance - standoff, 0.0)
    return SE2(
        base.x + travel * math.cos(heading),
        base.y + travel * math.sin(heading),
        heading + heading_offset,
    )
