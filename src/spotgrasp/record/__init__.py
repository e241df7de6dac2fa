"""The Rerun recorder: the one package that imports rerun and knows every entity path.

paths.py names the entity tree (DESIGN.md §3.4), recorder.py writes it, layout.py is the
viewer's blueprint, readback.py reads a finished file.
"""

from spotgrasp.record.draw import Shape, turn_boxes
from spotgrasp.record.layout import PLOTS, Layout
from spotgrasp.record.paths import (
    BASE_GOAL,
    EE_PATH,
    GRASP,
    METADATA,
    camera_path,
    measurement_path,
    metric_path,
    upright_path,
)
from spotgrasp.record.readback import recorded_entity_paths, recorded_timelines
from spotgrasp.record.recorder import Recorder

__all__ = [
    "BASE_GOAL",
    "EE_PATH",
    "GRASP",
    "METADATA",
    "PLOTS",
    "Layout",
    "Recorder",
    "Shape",
    "camera_path",
    "measurement_path",
    "metric_path",
    "recorded_entity_paths",
    "recorded_timelines",
    "turn_boxes",
    "upright_path",
]
