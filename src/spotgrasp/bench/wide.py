"""The dynamic-grasp benchmark's wide scene family (`spotgrasp bench --family wide`, issue 24):
bears nearer and farther, at any yaw and size, clutter close beside them, a box on the way in
some scenes, and floors and lights that no detector was trained on.

The bearing is bounded by what the robot can find without turning: no strategy searches by
turning Spot (the first look is the wrist camera's from the look poses; Spot's front cameras
join only near the bear), so the bear starts inside the wrist camera's view.
"""

from __future__ import annotations

import math

import numpy as np

from spotgrasp.config import OBJECT_CLASSES, SceneConfig, parse_scene
from spotgrasp.perception.datasets.synth_looks import UNSEEN_FLOORS, UNSEEN_LIGHTS

TARGET_RANGE = (1.5, 6.0)  # m from Spot's centre (issue 24)
# the bear's centre stays inside the wrist image of a look pose (LOOK_POSE or LOOK_FAR_POSE) to
# 21.5 deg at 1.5 m and 24 deg from 2 m on (forward kinematics with the colour camera's 52.5 deg
# horizontal view, FACTS §1; tests/test_bench_families.py checks the bound)
TARGET_BEARING = math.radians(21.0)
BEAR_SCALE = (0.8, 1.2)  # x nominal size (issue 24); the detectors' data spans 0.8-1.2 as well
DISTRACTOR_CLASSES = tuple(c for c in OBJECT_CLASSES if c != "teddy_bear")
DISTRACTORS = (1, 4)  # how many, both ends included (the standard family: 2-3)
P_NEAR_BEAR = 0.4  # a distractor drawn close to the bear, else anywhere in the field
NEAR_BEAR = (0.35, 0.8)  # m from the bear (issue 24: distractors from 0.35 m)
FIELD_RANGE = (1.2, 6.5)  # m from Spot, as the standard family's 1.2-5.5 m reaching past 6 m
FIELD_BEARING = math.radians(45.0)  # as the standard family's
PATH_CLEARANCE = 0.6  # m from the walking line for field distractors (as the standard family)
OBJECT_SPACING = 0.35  # m between any two objects (the configs' layout rule)
START_CLEARANCE = 0.8  # m from Spot's centre: its nose (0.445 m, sim/avoidance.py) + the spacing
PLACEMENT_TRIES = 200
# a box on the way: twice the catalogue's (a smaller one passes between Spot's legs, as in
# configs/box_on_the_way.yaml), on the straight line from 1.2 m past Spot's centre (its nose is at
# 0.45 m) to 1.2 m before the bear, at most BOX_OFFSET to a side (Spot is 0.5 m wide)
P_BOX_ON_THE_WAY = 0.35  # of the scenes whose bear is far enough for one (2.4 m or more)
BOX_SCALE = 2.0
BOX_FROM_SPOT = 1.2
BOX_FROM_BEAR = 1.2
BOX_OFFSET = 0.1
DESCRIPTION = (
    "bear 1.5-6 m away within 21 deg of ahead (the wrist camera's view; no "
    "strategy turns to search), scale 0.8-1.2, random yaw; 1-4 distractors, some 0.35-0.8 m "
    "from the bear; a box on the way in some scenes; floor tints and light directions no "
    "detector was trained on"
)


def wide_scene(seed: int, index: int) -> SceneConfig:
    """Scene `index` of the wide family drawn from `seed` (the same on every machine)."""
    rng = np.random.default_rng([seed, index, 1])  # apart from the standard family's draws
    distance = rng.uniform(*TARGET_RANGE)
    bearing = rng.uniform(-TARGET_BEARING, TARGET_BEARING)
    bear = np.array([distance * math.cos(bearing), distance * math.sin(bearing)])
    objects = [_object("bear", "teddy_bear", bear, rng, scale=rng.uniform(*BEAR_SCALE))]
    placed = [bear]
    if distance >= BOX_FROM_SPOT + BOX_FROM_BEAR and rng.random() < P_BOX_ON_THE_WAY:
        along = rng.uniform(BOX_FROM_SPOT, distance - BOX_FROM_BEAR)
        ahead = bear / distance
        side = np.array([-ahead[1], ahead[0]]) * rng.uniform(-BOX_OFFSET, BOX_OFFSET)
        box = along * ahead + side
        objects.append(_object("box_on_the_way", "box", box, rng, scale=BOX_SCALE))
        placed.append(box)
    wanted = int(rng.integers(DISTRACTORS[0], DISTRACTORS[1] + 1))
    distractors = 0
    for _ in range(PLACEMENT_TRIES):
        if distractors == wanted:
            break
        xy = _distractor_spot(bear, rng)
        if (
            xy is None
            or np.linalg.norm(xy) < START_CLEARANCE
            or min(np.linalg.norm(xy - p) for p in placed) < OBJECT_SPACING
        ):
            continue
        kind = DISTRACTOR_CLASSES[int(rng.integers(len(DISTRACTOR_CLASSES)))]
        objects.append(_object(f"{kind}{len(placed)}", kind, xy, rng))
        placed.append(xy)
        distractors += 1
    floor = list(UNSEEN_FLOORS)[int(rng.integers(len(UNSEEN_FLOORS)))]
    light = list(UNSEEN_LIGHTS)[int(rng.integers(len(UNSEEN_LIGHTS)))]
    return parse_scene(
        {
            "name": f"wide_{seed}_{index}",
            "seed": int(rng.integers(1 << 31)),
            "objects": objects,
            "target": "bear",
            "noise": {"base_tracking": "seed", "depth": "realistic"},
            "floor": UNSEEN_FLOORS[floor],
            "light": UNSEEN_LIGHTS[light],
        }
    )


def _object(name: str, kind: str, xy: np.ndarray, rng: np.random.Generator, scale=1.0) -> dict:
    return {
        "name": name,
        "class": kind,
        "x": float(xy[0]),
        "y": float(xy[1]),
        "yaw": float(rng.uniform(-math.pi, math.pi)),
        "scale": float(scale),
    }


def _distractor_spot(bear: np.ndarray, rng: np.random.Generator) -> np.ndarray | None:
    """A spot close to the bear (any side of it), or one in the field off the walking line;
    None when the field spot drawn is on the line."""
    if rng.random() < P_NEAR_BEAR:
        angle = rng.uniform(-math.pi, math.pi)
        return bear + rng.uniform(*NEAR_BEAR) * np.array([math.cos(angle), math.sin(angle)])
    r = rng.uniform(*FIELD_RANGE)
    b = rng.uniform(-FIELD_BEARING, FIELD_BEARING)
    xy = np.array([r * math.cos(b), r * math.sin(b)])
    along = float(np.clip(xy @ bear / (bear @ bear), 0.0, 1.0))
    return None if np.linalg.norm(xy - along * bear) < PATH_CLEARANCE else xy
