"""The localiser on views of a bear cut by the image border (issue 24): error and honesty of its
covariance, against taking the cut box as whole and against refusing it (what it did before).

The bear stands where the edge mix of the detector's data puts it (`synth_scene.
floor_spot_at_edge`: 20-95 % of it in view, across a random border of the wrist image in the
look pose), at a random yaw, with realistic depth noise; boxes are oracle boxes of its visible
pixels. Truth is the bear's bounding-box centre, used only to score.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.spatial.transform import Rotation

from spotgrasp.config import parse_scene
from spotgrasp.perception.datasets.synth_scene import floor_spot_at_edge
from spotgrasp.perception.detection.oracle import box_from_mask
from spotgrasp.perception.localisation.border import EDGE_NAMES, cut_edges, cut_names
from spotgrasp.perception.localisation.localise import LocaliserConfig, Measurement, measure
from spotgrasp.sim import randomise
from spotgrasp.sim.cameras import CAMERAS
from spotgrasp.sim.world import World

TARGET = "teddy_bear"
SPAN = (0.8, 6.0)  # m from the camera: the wrist's views of the floor in the look pose
SETTLE_S = 0.3  # the plush settles after it is placed
CHI2_3DOF_95 = 7.815  # a 95 % ellipsoid holds an error with this squared Mahalanobis distance
WHOLE_BOX = LocaliserConfig(border_margin_px=-np.inf)  # no edge is taken as hidden
MAX_TRIES = 20  # placements per view
Progress = Callable[[str], None]


def bench_cut_views(
    *, views: int = 100, seed: int = 0, progress: Progress = lambda _: None
) -> dict:
    """Localise `views` cut views both ways; a JSON-able report."""
    rng = np.random.default_rng(seed)
    scene = parse_scene(
        {
            "name": "cut_views",
            "seed": seed,
            "objects": [{"name": "bear", "class": TARGET, "x": 3.0, "y": 0.0}],
            "target": "bear",
            "noise": {"base_tracking": "none", "depth": "realistic"},
        }
    )
    rows = []
    with World(scene) as world:
        body = world.objects["bear"]
        upright = Rotation.from_quat(world.object_pose("bear").quaternion)
        pose = randomise.camera_pose(world, "wrist")
        lens = CAMERAS["wrist"].image
        for _ in range(views * MAX_TRIES):
            if len(rows) == views:
                break
            xy = floor_spot_at_edge(pose, lens, SPAN, rng)
            if xy is None or np.hypot(*xy) < 0.9:  # inside Spot's body
                continue
            yaw = Rotation.from_euler("z", rng.uniform(0, 2 * np.pi))
            randomise.place_on_floor(
                world, body, x=xy[0], y=xy[1], quaternion=(yaw * upright).as_quat()
            )
            world.run(SETTLE_S)
            frame = world.capture("wrist", segmentation=True)
            box = box_from_mask(frame.image_segmentation, body)
            if box is None:
                continue
            cut = cut_edges(box, frame.image_intrinsics, LocaliserConfig().border_margin_px)
            if not cut.any():
                continue
            truth = world.object_pose("bear").position
            rows.append(
                {
                    "cut_by": list(cut_names(cut)),
                    "range_m": round(float(np.linalg.norm(truth - frame.image_pose.position)), 3),
                    "cut_aware": _score(measure(frame, box, TARGET), truth),
                    "whole_box": _score(measure(frame, box, TARGET, WHOLE_BOX), truth),
                }
            )
            if len(rows) % 20 == 0:
                progress(f"{len(rows)} of {views} views")
    groups = {side: [r for r in rows if side in r["cut_by"]] for side in EDGE_NAMES}
    return {
        "benchmark": "localisation of cut views",
        "boxes": "oracle (visible pixels)",
        "camera": "wrist",
        "seed": seed,
        "views": len(rows),
        "summary": {
            name: {way: _summarise(group, way) for way in ("cut_aware", "whole_box")}
            for name, group in {"all": rows, **groups}.items()
        },
        "rows": rows,
    }


def _score(m: Measurement | None, truth: np.ndarray) -> dict | None:
    if m is None:
        return None
    error = m.position - truth
    return {
        "method": m.method,
        "error_m": round(float(np.linalg.norm(error)), 4),
        "nees": round(float(error @ np.linalg.solve(m.covariance, error)), 3),
    }


def _summarise(rows: list[dict], way: str) -> dict:
    got = [r[way] for r in rows if r[way] is not None]
    errors = np.array([g["error_m"] for g in got])
    nees = np.array([g["nees"] for g in got])
    return {
        "views": len(rows),
        "measured": len(got),
        "median_error_m": round(float(np.median(errors)), 4) if got else None,
        "p90_error_m": round(float(np.percentile(errors, 90)), 4) if got else None,
        "in_95_ellipsoid": round(float(np.mean(nees < CHI2_3DOF_95)), 3) if got else None,
    }


def cut_views_table(report: dict) -> str:
    lines = [
        "# Localisation of a bear cut by the image border (wrist camera, oracle boxes)",
        "",
        f"{report['views']} views, seed {report['seed']}. Before issue 24 the localiser refused "
        "every one of them (no estimate). `whole box`: the cut box measured as if whole.",
        "",
        "| cut by | views | median error, cut-aware (whole box) | p90 | in the 95 % ellipsoid |",
        "| --- | --- | --- | --- | --- |",
    ]
    for name, ways in report["summary"].items():
        new, old = ways["cut_aware"], ways["whole_box"]
        if not new["views"]:
            continue
        lines.append(
            f"| {name} | {new['views']} "
            f"| {_cm(new['median_error_m'])} ({_cm(old['median_error_m'])}) "
            f"| {_cm(new['p90_error_m'])} ({_cm(old['p90_error_m'])}) "
            f"| {_share(new['in_95_ellipsoid'])} ({_share(old['in_95_ellipsoid'])}) |"
        )
    return "\n".join(lines) + "\n"


def _cm(value: float | None) -> str:
    return "–" if value is None else f"{100 * value:.1f} cm"


def _share(value: float | None) -> str:
    return "–" if value is None else f"{100 * value:.0f} %"
