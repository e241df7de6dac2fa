"""The viewer's layout: what a person sees on opening a recording.

Left, the 3D world framed on Spot and its target, with the plots of what changes over time under
it; right, the wrist camera beside a close-up of the target (where the grasp happens), Spot's
front cameras upright (as its tablet shows them), then the outcome beside tabs with the events,
the 3D views' legend, the run's description, each depth image and each raw image. Time runs on
`sim_time` at real-time speed. Back-projected depth is hidden in 3D (toggle it with the eye icon
in the blueprint tree): at ~400k points a frame it hides the scene.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import rerun.blueprint as rrb
import rerun.blueprint.archetypes as rrbe
import rerun.blueprint.encodings as rrbc

from spotgrasp.record.paths import (
    EVENTS,
    LEGEND,
    METADATA,
    METRICS,
    OUTCOME,
    SIM_TIME_TIMELINE,
    WORLD,
    camera_path,
    upright_path,
)

# Plot panels: `metrics/<key>/<series>`, one panel per key (units differ between panels).
PLOTS: dict[str, str] = {
    "distance": "to target (m)",
    "estimate": "estimate (m)",
    "base": "base (m/s, m)",
    "phase": "phase",
    "gripper": "gripper (mm, N)",
    "lift": "lift height (m)",
}
# Each plot's legend in the corner its lines leave free: distances and the estimate's error
# fall, the gripper closes late, the phase and the lift rise at the end, the base stops.
_LEGEND_CORNERS = {
    "distance": "RightTop",
    "estimate": "RightTop",
    "base": "RightTop",
    "phase": "LeftTop",
    "gripper": "LeftBottom",
    "lift": "LeftTop",
}
_PLOT_COLUMNS = 3
# The 3D eye, relative to the walk's length L, looking at the point 0.45 L along it: back
# 0.2 L, to the right 0.85 L + 0.5 m, up 0.3 L + 0.6 m (about 3.4 m away for a 3 m walk): from
# Spot's right side, so that it walks left to right with all of its body at the start and the
# target both in view (at 0.6 L and 0.7 L aside, its rear was cut off at the start).
_LOOK_ALONG = 0.45
_EYE_BACK, _EYE_RIGHT, _EYE_UP = (0.2, 0.0), (0.85, 0.5), (0.3, 0.6)
# The close-up of the grasp: from ahead and to the right of the target, where neither the arm
# nor Spot's body hides the gripper as it closes and lifts.
_CLOSE_AHEAD, _CLOSE_RIGHT, _CLOSE_UP = 0.5, 0.8, 0.6  # m
_LOOK_HEIGHT = 0.3  # m: about the bear's and the gripper's height at the grasp
# Legend of the 3D views, a tab of its own: in a view's title it was cut on narrow windows.
LEGEND_3D = """\
| colour | in the 3D views |
|---|---|
| orange | the target's estimate (point, 2-sigma ellipsoid), labelled with its age |
| magenta | the chosen grasp (tool frame, approach arrow), the tool's trail |
| blue | the base goal (arrow: heading), the base's trail |
| yellow | the planned tool path |
| green / red | a camera's measurement of the target, fused / rejected |
"""


@dataclass(frozen=True)
class Layout:
    """What the layout needs to know of a run: its cameras and where the action is."""

    cameras: Sequence[str]
    upright: Sequence[str]  # cameras whose image is also logged turned upright
    depth_ranges_m: Mapping[str, tuple[float, float]]
    robot_start_xy: tuple[float, float]
    target_xy: tuple[float, float]


def blueprint(layout: Layout) -> rrb.Blueprint:
    world = rrb.Vertical(_world_view(layout), _plots(), row_shares=[3, 2])
    cameras = [c for c in layout.cameras if c != "wrist"]
    main = [_image_view(c, upright=c in layout.upright) for c in cameras]
    top: list[rrb.View] = [_image_view("wrist", upright=False)] if "wrist" in layout.cameras else []
    right: list[rrb.Container | rrb.View] = [rrb.Horizontal(*top, _close_up(layout))]
    shares: list[float] = [3]
    if main:
        right.append(rrb.Horizontal(*reversed(main)))  # as Spot's tablet: right camera left
        shares.append(2)
    right.append(
        rrb.Horizontal(rrb.TextDocumentView(origin=OUTCOME, name="outcome"), _tabs(layout))
    )
    shares.append(2)
    column = rrb.Vertical(*right, row_shares=shares)
    return rrb.Blueprint(
        rrb.Horizontal(world, column, column_shares=[3, 2]),
        rrb.BlueprintPanel(expanded=False),
        rrb.SelectionPanel(expanded=False),
        # paused at the start, the scrub bar only: the views get the room
        rrb.TimePanel(
            timeline=SIM_TIME_TIMELINE, playback_speed=1.0, play_state="paused", state="collapsed"
        ),
    )


def _walk(layout: Layout) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Spot's start, the unit vectors ahead (to the target) and to its right, the length."""
    start, target = np.asarray(layout.robot_start_xy), np.asarray(layout.target_xy)
    length = float(np.linalg.norm(target - start))
    ahead = (target - start) / max(length, 1e-6)
    return start, ahead, np.array([ahead[1], -ahead[0]]), length


def _world_view(layout: Layout) -> rrb.Spatial3DView:
    start, ahead, right, length = _walk(layout)
    look = start + _LOOK_ALONG * length * ahead
    back = _EYE_BACK[0] * length + _EYE_BACK[1]
    aside = _EYE_RIGHT[0] * length + _EYE_RIGHT[1]
    eye = [*(look - back * ahead + aside * right), _EYE_UP[0] * length + _EYE_UP[1]]
    return _view_3d(layout, "world", eye, [*look, _LOOK_HEIGHT])


def _close_up(layout: Layout) -> rrb.Spatial3DView:
    _, ahead, right, _ = _walk(layout)
    target = np.asarray(layout.target_xy)
    eye = [*(target + _CLOSE_AHEAD * ahead + _CLOSE_RIGHT * right), _CLOSE_UP]
    return _view_3d(layout, "grasp (close-up)", eye, [*target, _LOOK_HEIGHT / 2])


def _view_3d(
    layout: Layout, name: str, eye: Sequence[float], look: Sequence[float]
) -> rrb.Spatial3DView:
    hidden = {camera_path(c, "depth"): rrb.EntityBehavior(visible=False) for c in layout.cameras}
    return rrb.Spatial3DView(
        origin=WORLD,
        name=name,
        overrides=hidden,
        eye_controls=rrb.EyeControls3D(position=eye, look_target=look, eye_up=[0, 0, 1]),
    )


def _plots() -> rrb.Grid:
    views = [
        rrb.TimeSeriesView(
            origin=f"{METRICS}/{key}",
            name=title,
            plot_legend=rrb.PlotLegend(corner=_LEGEND_CORNERS[key]),
        )
        for key, title in PLOTS.items()
    ]
    return rrb.Grid(*views, grid_columns=_PLOT_COLUMNS)


_IMAGE_ONLY = ["+ $origin/**", "- $origin/depth/**"]  # detections drawn over the image


def _image_view(camera: str, *, upright: bool) -> rrb.Spatial2DView:
    if upright:
        return rrb.Spatial2DView(origin=upright_path(camera), name=f"{camera} (upright)")
    return rrb.Spatial2DView(origin=camera_path(camera), contents=_IMAGE_ONLY, name=camera)


def _tabs(layout: Layout) -> rrb.Tabs:
    depth = [
        rrb.Spatial2DView(
            origin=upright_path(c, "depth") if c in layout.upright else camera_path(c, "depth"),
            name=f"{c} depth {low:g}-{high:g} m (blue near, red far)",
        )
        for c, (low, high) in layout.depth_ranges_m.items()
    ]
    raw = [
        rrb.Spatial2DView(origin=camera_path(c), contents=_IMAGE_ONLY, name=f"{c} raw (as sensed)")
        for c in layout.upright
    ]
    columns = rrbe.TextLogColumns(
        timeline_columns=[rrbc.TimelineColumn(SIM_TIME_TIMELINE)],
        text_log_columns=[rrbc.TextLogColumn("LogLevel"), rrbc.TextLogColumn("Body")],
    )
    return rrb.Tabs(
        rrb.TextLogView(origin=EVENTS, name="events", columns=columns),
        rrb.TextDocumentView(origin=LEGEND, name="legend"),
        rrb.TextDocumentView(origin=METADATA, name="run"),
        *depth,
        *raw,
    )
