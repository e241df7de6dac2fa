"""The viewer's layout: what a person sees on opening a recording.

Left, the 3D world framed on Spot and its target, with the plots of what changes over time under
it; right, the wrist camera large, Spot's front cameras upright (as its tablet shows them), then
the outcome beside tabs with the events, the run's description, each depth image and each raw
image. Back-projected depth is hidden in 3D (toggle it with the eye icon in the blueprint tree):
at ~400k points a frame it hides the scene.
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
    METADATA,
    METRICS,
    OUTCOME,
    SIM_TIME_TIMELINE,
    STEP_TIMELINE,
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
_PLOT_COLUMNS = 3
# The 3D eye, relative to the walk's length L, from its middle: back 0.1 L + 0.3 m, to the right
# 0.8 L + 0.6 m, up 0.4 L + 0.8 m (about 3.7 m away for a 3 m walk): from Spot's right side, so
# that it walks left to right and it and its target are about as far, filling the view.
_EYE_BACK, _EYE_RIGHT, _EYE_UP = (0.1, 0.3), (0.8, 0.6), (0.4, 0.8)
# The 3D view's title is its legend: labels beside the bear (estimate, grasp) hid each other.
_LEGEND_3D = (
    "world · orange: estimate (2σ) · magenta: grasp, tool trail · blue: base goal, trail"
    " · yellow: tool path"
)
_LOOK_HEIGHT = 0.3  # m: about the bear's and the gripper's height at the grasp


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
    right: list[rrb.Container | rrb.View] = []
    shares: list[float] = []
    if "wrist" in layout.cameras:
        right.append(_image_view("wrist", upright=False))
        shares.append(3)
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
        rrb.TimePanel(timeline=STEP_TIMELINE, play_state="paused", state="collapsed"),
    )


def _world_view(layout: Layout) -> rrb.Spatial3DView:
    start, target = np.asarray(layout.robot_start_xy), np.asarray(layout.target_xy)
    length = float(np.linalg.norm(target - start))
    ahead = (target - start) / max(length, 1e-6)
    right = np.array([ahead[1], -ahead[0]])
    middle = (start + target) / 2
    back = _EYE_BACK[0] * length + _EYE_BACK[1]
    aside = _EYE_RIGHT[0] * length + _EYE_RIGHT[1]
    eye_xy = middle - back * ahead + aside * right
    eye_z = _EYE_UP[0] * length + _EYE_UP[1]
    hidden = {camera_path(c, "depth"): rrb.EntityBehavior(visible=False) for c in layout.cameras}
    return rrb.Spatial3DView(
        origin=WORLD,
        name=_LEGEND_3D,
        overrides=hidden,
        eye_controls=rrb.EyeControls3D(
            position=[*eye_xy, eye_z], look_target=[*middle, _LOOK_HEIGHT], eye_up=[0, 0, 1]
        ),
    )


def _plots() -> rrb.Grid:
    views = [
        rrb.TimeSeriesView(origin=f"{METRICS}/{key}", name=title) for key, title in PLOTS.items()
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
            origin=camera_path(c, "depth"),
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
        rrb.TextDocumentView(origin=METADATA, name="run"),
        *depth,
        *raw,
    )
