"""The dynamic-grasp benchmark's standard scene family (`spotgrasp bench`, the sealed tables'
scenes): the bear 2.5-5 m from Spot within the wrist camera's view at a random yaw, two or three
distractors off the line Spot walks. Spot's seed tracking error and realistic depth noise.
"""

from __future__ import annotations

import math

import numpy as np

from spotgrasp.config import SceneConfig, parse_scene
from spotgrasp.geometry import segment_distance

TARGET_RANGE = (2.5, 5.0)  # m from Spot's centre (issue 6)
TARGET_BEARING = math.radians(20.0)  # the wrist camera sees +-26 deg in the look pose (FACTS §1)
DISTRACTOR_RANGE = (1.2, 5.5)
DISTRACTOR_BEARING = math.radians(45.0)
DISTRACTOR_CLASSES = ("duck", "mug", "box")
PATH_CLEARANCE = 0.6  # m between a distractor and the line Spot walks (its body is 1.1 m long)
OBJECT_SPACING = 0.5  # m between objects (configs layout rule: >= 0.35)
DESCRIPTION = "bear 2.5-5 m away in the wrist camera's view, random yaw, distractors"


def random_scene(seed: int, index: int) -> SceneConfig:
    """Scene `index` of the set drawn from `seed` (the same on every machine)."""
    rng = np.random.default_rng([seed, index])
    distance = rng.uniform(*TARGET_RANGE)
    bearing = rng.uniform(-TARGET_BEARING, TARGET_BEARING)
    bear = np.array([distance * math.cos(bearing), distance * math.sin(bearing)])
    objects = [
        {
            "name": "bear",
            "class": "teddy_bear",
            "x": float(bear[0]),
            "y": float(bear[1]),
            "yaw": float(rng.uniform(-math.pi, math.pi)),
        }
    ]
    placed = [bear]
    wanted = int(rng.integers(2, 4))
    for _ in range(200):
        if len(placed) > wanted:
            break
        r = rng.uniform(*DISTRACTOR_RANGE)
        b = rng.uniform(-DISTRACTOR_BEARING, DISTRACTOR_BEARING)
        xy = np.array([r * math.cos(b), r * math.sin(b)])
        if (
            segment_distance(xy, np.zeros(2), bear) < PATH_CLEARANCE
            or min(np.linalg.norm(xy - p) for p in placed) < OBJECT_SPACING
        ):
            continue
        kind = DISTRACTOR_CLASSES[int(rng.integers(len(DISTRACTOR_CLASSES)))]
        objects.append(
            {
                "name": f"{kind}{len(placed)}",
                "class": kind,
                "x": float(xy[0]),
                "y": float(xy[1]),
                "yaw": float(rng.uniform(-math.pi, math.pi)),
            }
        )
        placed.append(xy)
    return parse_scene(
        {
            "name": f"bench_{seed}_{index}",
            "seed": int(rng.integers(1 << 31)),
            "objects": objects,
            "target": "bear",
            "noise": {"base_tracking": "seed", "depth": "realistic"},
        }
    )
