"""The moving scene family (`spotgrasp bench --family moving`, issue 35): the standard family's
scene with its bear carried along the floor (scene key `objects[i].motion`, sim/carrier.py) at
0.05-0.4 m/s in any direction, starting within the first 3 s and stopping 1-5 s later. A
distractor in the bear's way is left out of the scene, so that a bear never pushes one; the
bear's path keeps clear of where Spot stands.
"""

from __future__ import annotations

import math

import numpy as np

from spotgrasp.bench.standard import OBJECT_SPACING, random_scene
from spotgrasp.config import SceneConfig, dump_scene, parse_scene
from spotgrasp.geometry import segment_distance

SPEED_RANGE = (0.05, 0.4)  # m/s (issue 35)
START_RANGE = (0.0, 3.0)  # s after the run starts: before, during or after the first look
DURATION_RANGE = (1.0, 5.0)  # s
SPOT_CLEARANCE = 1.2  # m between the bear's path and Spot's centre where it starts
MOVING_STREAM = 1 << 24  # the motion's random stream beside the scene's: the standard draws stay
DRAWS = 100  # motions drawn at most; then the bear moves straight away from Spot
DESCRIPTION = (
    "the standard family's scenes, the bear carried 0.05-0.4 m/s in any direction for 1-5 s, "
    "starting within 3 s"
)


def moving_scene(seed: int, index: int) -> SceneConfig:
    """Scene `index` of the moving set drawn from `seed`: the standard scene, its bear moving."""
    scene = dump_scene(random_scene(seed, index))
    rng = np.random.default_rng([seed, index, MOVING_STREAM])
    bear = next(o for o in scene["objects"] if o["name"] == scene["target"])
    start = np.array([bear["x"], bear["y"]])
    for _ in range(DRAWS):
        speed, heading = rng.uniform(*SPEED_RANGE), rng.uniform(-math.pi, math.pi)
        velocity = speed * np.array([math.cos(heading), math.sin(heading)])
        duration = rng.uniform(*DURATION_RANGE)
        if segment_distance(np.zeros(2), start, start + velocity * duration) >= SPOT_CLEARANCE:
            break
    else:
        velocity = speed * start / np.linalg.norm(start)
    end = start + velocity * duration
    bear["motion"] = {
        "velocity": [float(velocity[0]), float(velocity[1])],
        "start_s": float(rng.uniform(*START_RANGE)),
        "duration_s": float(duration),
    }
    scene["objects"] = [
        o
        for o in scene["objects"]
        if o is bear or segment_distance(np.array([o["x"], o["y"]]), start, end) >= OBJECT_SPACING
    ]
    scene["name"] = f"moving_{seed}_{index}"
    return parse_scene(scene, f"moving scene {index} of seed {seed}")
