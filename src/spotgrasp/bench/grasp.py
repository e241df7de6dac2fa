"""Grasp benchmarks: planning speed over random reachable targets, and a map of stationary-grasp
success over object placements around Spot, with the report's allowed pie drawn on it.

The stationary map takes the perceiver as an argument and says which one it ran with.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from scipy.spatial.transform import Rotation

from spotgrasp.config import SceneConfig
from spotgrasp.files import save_figure
from spotgrasp.geometry import SE2
from spotgrasp.inprocess.runs import run_static_grasp
from spotgrasp.planning import ik, motion
from spotgrasp.record import Recorder
from spotgrasp.sim.avoidance import BODY_HALF_LENGTH, BODY_HALF_WIDTH
from spotgrasp.sim.cameras import CAMERAS
from spotgrasp.sim.kinematics import load_arm_chain
from spotgrasp.sim.planning_scene import PlanningScene
from spotgrasp.sim.robot import LOOK_POSE
from spotgrasp.sim.world import World
from spotgrasp.tasks.static_grasp import Perceiver

REPORT_REACH = 1.0  # m from Spot's centre: "within approximately 1 metre" (FACTS §5)
REPORT_EDGE_MARGIN = 0.15  # share of the image width lost at each side: no depth there (Table 5.2)
BEAR_CENTRE_HEIGHT = 0.14  # m: the upright bear's bounding-box centre (FACTS §3: 0.28 tall)


def bench_planning(count: int = 200, seed: int = 0, planner: str = "RRTConnect") -> dict:
    """IK + OMPL + time parametrisation from the look pose to random reachable tool poses in
    front of Spot (x 0.55-1.1 m, |y| <= 0.5 m, z 0.08-0.35 m, within 35 deg of top-down)."""
    chain = load_arm_chain()
    rng = np.random.default_rng(seed)
    with PlanningScene() as scene, World(_empty_scene(), settle=False) as world:
        limits = ik.planning_limits(world.robot.arm_limits)
        scene.set_base(SE2(0.0, 0.0, 0.0))
        free = scene.collision_fn()
        start = np.asarray(LOOK_POSE)
        rows, tried = [], 0
        while len(rows) < count:
            tried += 1
            target = _random_target(rng, chain.body_height)
            began = time.perf_counter()
            solutions = ik.solve(
                chain,
                target,
                limits=limits,
                is_valid=free,
                seeds=[start],
                rng=rng,
                reference=start,
                max_solutions=1,
            )
            ik_time = time.perf_counter() - began
            if not solutions:
                continue  # not reachable: not a planning problem
            path = motion.plan(start, solutions[0], free, limits, seed=tried, planner=planner)
            if path is not None:
                motion.time_parametrise(path.waypoints, limits)
            total = time.perf_counter() - began
            rows.append(
                {
                    "ik_s": ik_time,
                    "total_s": total,
                    "motion_s": total - ik_time,
                    "success": path is not None,
                    "method": None if path is None else path.planner,
                    "waypoints": 0 if path is None else len(path.waypoints),
                }
            )
    summary = {key: _stats([r[key] for r in rows]) for key in ("ik_s", "motion_s", "total_s")}
    return {
        "benchmark": "planning",
        "planner": planner,
        "seed": seed,
        "targets": count,
        "sampled": tried,
        "success_rate": sum(r["success"] for r in rows) / count,
        "direct_share": sum(r["method"] == "direct" for r in rows) / count,
        "times": summary,
        "rows": rows,
    }


def _random_target(rng: np.random.Generator, body_height: float) -> np.ndarray:
    out = np.eye(4)
    tilt = Rotation.from_rotvec(rng.uniform(0, np.radians(35)) * _unit(rng))
    out[:3, :3] = (
        tilt * Rotation.from_euler("zx", [rng.uniform(-np.pi, np.pi), np.pi])
    ).as_matrix()
    out[:3, 3] = [
        rng.uniform(0.55, 1.1),
        rng.uniform(-0.5, 0.5),
        rng.uniform(0.08, 0.35) - body_height,
    ]
    return out


def _unit(rng: np.random.Generator) -> np.ndarray:
    angle = rng.uniform(0, 2 * np.pi)
    return np.array([np.cos(angle), np.sin(angle), 0.0])


def _stats(values: list[float]) -> dict:
    v = np.asarray(values)
    return {
        "median": float(np.median(v)),
        "p95": float(np.percentile(v, 95)),
        "max": float(v.max()),
    }


def _empty_scene() -> SceneConfig:
    from spotgrasp.config import parse_scene

    return parse_scene(
        {
            "name": "bench",
            "objects": [{"name": "bear", "class": "teddy_bear", "x": 5.0, "y": 5.0}],
            "target": "bear",
            "sim": {"renderer": "tiny"},
        }
    )


def report_pie(step: float = 0.01) -> tuple[np.ndarray, float]:
    """The report's allowed area (FACTS §5): bear centres within 1 m of Spot's centre that Spot's
    front-left depth camera sees away from its image sides; a boolean grid and its area (m^2)."""
    spec = CAMERAS["spot_left"]
    with World(_empty_scene(), settle=False) as world:
        pose = world.robot.link_pose(spec.depth_link)
    xs = np.arange(0.0, REPORT_REACH + step, step)
    ys = np.arange(-REPORT_REACH, REPORT_REACH + step, step)
    gx, gy = np.meshgrid(xs, ys)
    points = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, BEAR_CENTRE_HEIGHT)], axis=1)
    optical = pose.inverse().apply(points)
    ahead = optical[:, 2] > spec.depth_range[0]
    pixels = spec.depth.project(np.where(ahead[:, None], optical, 1.0))
    lens = spec.depth
    margin_u, margin_v = REPORT_EDGE_MARGIN * lens.width, REPORT_EDGE_MARGIN * lens.height
    inside = (
        ahead
        & (pixels[:, 0] > margin_u)
        & (pixels[:, 0] < lens.width - margin_u)
        & (pixels[:, 1] > margin_v)
        & (pixels[:, 1] < lens.height - margin_v)
        & (np.hypot(points[:, 0], points[:, 1]) <= REPORT_REACH)
    )
    return inside.reshape(gx.shape), float(inside.sum() * step * step)


def bench_stationary_map(
    base_scene: Callable[[float, float, float], SceneConfig],
    perceiver: Perceiver,
    *,
    xs: np.ndarray,
    ys: np.ndarray,
    yaws_per_cell: int,
    seed: int = 0,
    progress: Callable[[str], None] = lambda _: None,
) -> dict:
    """One stationary grasp per (x, y, yaw) placement; yaws drawn per cell from the seed."""
    rng = np.random.default_rng(seed)
    rows = []
    for x in xs:
        for y in ys:
            yaws = rng.uniform(-np.pi, np.pi, yaws_per_cell)
            if inside_spot(float(x), float(y)):
                continue
            for yaw in yaws:
                started = time.perf_counter()
                result = run_static_grasp(
                    base_scene(float(x), float(y), float(yaw)),
                    perceiver=perceiver,
                    recorder=Recorder.disabled(),
                )
                rows.append(
                    {
                        "x": float(x),
                        "y": float(y),
                        "yaw": float(yaw),
                        **result.to_json(),
                        "wall_s": time.perf_counter() - started,
                    }
                )
                progress(f"{x:.2f} {y:.2f} {yaw:+.2f}: {result.failure or 'success'}")
    return {**summarise_map(rows, xs, ys), "yaws_per_cell": yaws_per_cell}


OUT_OF_REGION = ("unreachable", "not_detected", "no_depth")


def summarise_map(rows: list[dict], xs: np.ndarray, ys: np.ndarray) -> dict:
    """Success inside the region the arm reaches and the cameras see, and that region's area
    beside the report's pie. A cell is in the region when none of its trials ended unreachable
    or unseen."""
    step_x = float(xs[1] - xs[0]) if len(xs) > 1 else 0.1
    step_y = float(ys[1] - ys[0]) if len(ys) > 1 else 0.1
    cells: dict[tuple[float, float], list[dict]] = {}
    for row in rows:
        cells.setdefault((row["x"], row["y"]), []).append(row)
    region = [c for c, rs in cells.items() if all(r["failure"] not in OUT_OF_REGION for r in rs)]
    inside = [r for c in region for r in cells[c]]
    reachable_visible = [r for r in rows if r["failure"] not in OUT_OF_REGION]
    _, pie_area = report_pie()
    area = len(region) * step_x * step_y
    failures: dict[str, int] = {}
    for r in inside:
        if r["failure"]:
            failures[r["failure"]] = failures.get(r["failure"], 0) + 1
    return {
        "benchmark": "stationary_grasp_map",
        "trials": len(rows),
        "region_cells": len(region),
        "region_area_m2": area,
        "report_pie_area_m2": pie_area,
        "area_ratio": area / pie_area if pie_area else None,
        "success_in_region": sum(r["success"] for r in inside) / max(len(inside), 1),
        "trials_in_region": len(inside),
        "success_reachable_visible_trials": sum(r["success"] for r in reachable_visible)
        / max(len(reachable_visible), 1),
        "trials_reachable_visible": len(reachable_visible),
        "failures_in_region": failures,
        "grid": {"x": [float(v) for v in xs], "y": [float(v) for v in ys]},
        "rows": rows,
    }


def plot_map(report: dict, path) -> None:
    """Placements coloured by outcome, the region, and the report's pie outline."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pie, _ = report_pie()
    fig, ax = plt.subplots(figsize=(7, 8))
    xs = np.arange(0.0, REPORT_REACH + 0.01, 0.01)
    ys = np.arange(-REPORT_REACH, REPORT_REACH + 0.01, 0.01)
    ax.contourf(ys, xs, pie.T.astype(float), levels=[0.5, 1.5], colors=["#b28dff"], alpha=0.5)
    colours = {
        None: "tab:green",
        "unreachable": "lightgrey",
        "not_detected": "black",
        "no_depth": "dimgrey",
    }
    for row in report["rows"]:
        colour = colours.get(row["failure"], "tab:red")
        ax.scatter(row["y"], row["x"], c=colour, s=30, marker=(3, 0, np.degrees(row["yaw"])))
    ax.add_patch(plt.Rectangle((-0.13, -0.445), 0.26, 0.89, color="gold", alpha=0.6))
    ax.set_xlabel("y (m, left +)")
    ax.set_ylabel("x (m, ahead +)")
    ax.invert_xaxis()
    ax.set_aspect("equal")
    ax.set_title(
        f"Stationary grasp: {report['success_in_region']:.1%} in region "
        f"({report['region_area_m2']:.2f} m², {report['area_ratio']:.1f}x the report's pie)"
    )
    handles = [
        plt.Line2D([], [], ls="", marker="o", c=c, label=str(k or "success"))
        for k, c in colours.items()
    ]
    handles += [
        plt.Line2D([], [], ls="", marker="o", c="tab:red", label="grasp failure"),
        plt.Rectangle((0, 0), 1, 1, color="#b28dff", alpha=0.5, label="report's pie"),
    ]
    ax.legend(handles=handles, loc="lower right", fontsize=8)
    save_figure(fig, path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def planning_table(report: dict) -> str:
    times = report["times"]
    rows = "".join(
        f"| {name.removesuffix('_s')} | {v['median'] * 1e3:.1f} | {v['p95'] * 1e3:.1f} "
        f"| {v['max'] * 1e3:.1f} |\n"
        for name, v in times.items()
    )
    return (
        f"# Arm planning speed ({report['targets']} random reachable targets in front of Spot)\n\n"
        f"{report['processor']}, {report['cpus']} CPUs (load {report['load_average_1min']}), "
        f"commit {report['commit']}, seed {report['seed']}. Start: look pose. Planner "
        f"{report['planner']}; `spotgrasp bench planning`.\n\n"
        "| part | median ms | 95th pct ms | max ms |\n| --- | --- | --- | --- |\n"
        + rows
        + f"\nPlanning success: {report['success_rate']:.1%} of {report['targets']} "
        f"(direct joint-space segment valid: {report['direct_share']:.0%}); "
        f"{report['sampled']} targets sampled to find {report['targets']} with a collision-free "
        "IK solution.\n"
    )


# The grid reaches past where the arm and the cameras do, on every side, beside Spot's front
# legs too: the region is what the trials say, not what the grid allows.
MAP_XS = np.round(np.arange(0.3, 1.06, 0.15), 2)  # m ahead of Spot's centre
MAP_YS = np.round(np.arange(-0.9, 0.91, 0.15), 2)  # m to its left
MAP_YAWS_PER_CELL = 2
# Placements whose bear (half its 0.23 x 0.19 m diagonal: 0.15 m) would stand inside Spot (1.1 x
# 0.5 m, FACTS §2; the nose at 0.445 m) are left out.
BEAR_RADIUS = 0.15


def inside_spot(x: float, y: float) -> bool:
    return abs(x) < BODY_HALF_LENGTH + BEAR_RADIUS and abs(y) < BODY_HALF_WIDTH + BEAR_RADIUS


def map_scene(x: float, y: float, yaw: float) -> SceneConfig:
    """The bear alone at a placement, depth noise realistic."""
    from spotgrasp.config import parse_scene

    return parse_scene(
        {
            "name": "grasp_map",
            "seed": 0,
            "objects": [{"name": "bear", "class": "teddy_bear", "x": x, "y": y, "yaw": yaw}],
            "target": "bear",
            "noise": {"base_tracking": "none", "depth": "realistic"},
        }
    )


def stationary_map_table(report: dict) -> str:
    xs, ys = report["grid"]["x"], report["grid"]["y"]
    return (
        "# Stationary grasp success map\n\n"
        f"{report['processor']}, {report['cpus']} CPUs (load {report['load_average_1min']}), "
        f"commit {report['commit']}. Perception: {report['perceiver']}. "
        "`spotgrasp bench grasp-map`.\n"
        f"Grid x {xs[0]}..{xs[-1]} m, y {ys[0]}..{ys[-1]} m, step {xs[1] - xs[0]:.2f} m, "
        f"{report['yaws_per_cell']} random yaws per cell ({report['trials']} trials).\n\n"
        f"- success inside the reachable + visible region: {report['success_in_region']:.1%} "
        f"of {report['trials_in_region']} trials\n"
        f"- region area {report['region_area_m2']:.2f} m² vs the report's pie "
        f"{report['report_pie_area_m2']:.3f} m²: {report['area_ratio']:.1f}x\n"
        f"- failures inside: {report['failures_in_region']}\n"
        f"- all reachable+visible trials: {report['success_reachable_visible_trials']:.1%} of "
        f"{report['trials_reachable_visible']}\n\n![map](stationary_grasp_map.png)\n"
    )
