"""Every entity path and timeline of a recording (DESIGN.md §3.4): the one place that names them.

`world/` is the 3D scene in the odom frame; `upright/` holds Spot's camera images turned upright
(2D only: outside `world/`, so not drawn in 3D); `metrics/` the plotted time series; `run/` the
run's description, its outcome and its events.
"""

from __future__ import annotations

from typing import Literal

WORLD = "world"
ROBOT = f"{WORLD}/robot"
OBJECTS = f"{WORLD}/objects"
CAMERAS = f"{WORLD}/cameras"
ESTIMATES = f"{WORLD}/estimates"
PLAN = f"{WORLD}/plan"
BASE_GOAL = f"{PLAN}/base_goal"
EE_PATH = f"{PLAN}/ee_path"
GRASP = f"{PLAN}/grasp"
PRE_GRASP = f"{PLAN}/pre_grasp"
TRAILS = f"{WORLD}/trails"  # where the base and the tool have been
UPRIGHT = "upright"
METRICS = "metrics"
RUN = "run"
METADATA = f"{RUN}/metadata"
OUTCOME = f"{RUN}/outcome"
EVENTS = f"{RUN}/events"
LEGEND = f"{RUN}/legend"  # what the colours of the 3D views mean
STEP_TIMELINE = "step"
SIM_TIME_TIMELINE = "sim_time"

CameraPart = Literal["", "image", "depth", "detections"]


def robot_link_path(link: str) -> str:
    return f"{ROBOT}/{link}"


def object_path(name: str) -> str:
    return f"{OBJECTS}/{name}"


def camera_path(camera: str, part: CameraPart = "") -> str:
    """`world/cameras/<camera>` or one of its `image`, `depth`, `detections` children."""
    return f"{CAMERAS}/{camera}/{part}" if part else f"{CAMERAS}/{camera}"


def upright_path(camera: str, part: Literal["", "image", "depth", "detections"] = "") -> str:
    """`upright/<camera>`: a rolled camera's image, depth and boxes turned upright, as Spot's
    tablet shows them."""
    return f"{UPRIGHT}/{camera}/{part}" if part else f"{UPRIGHT}/{camera}"


def estimate_path(name: str) -> str:
    return f"{ESTIMATES}/{name}"


def measurement_path(name: str, camera: str) -> str:
    """`world/estimates/<name>/measurements/<camera>`: that camera's ray and points."""
    return f"{ESTIMATES}/{name}/measurements/{camera}"


def trail_path(what: Literal["base", "tool"]) -> str:
    return f"{TRAILS}/{what}"


def metric_path(plot: str, series: str) -> str:
    """`metrics/<plot>/<series>`: one line of one plot panel."""
    return f"{METRICS}/{plot}/{series}"
