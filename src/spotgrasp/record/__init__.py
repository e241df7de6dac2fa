"""The Rerun recorder: the one package that imports rerun and knows every entity path.

paths.py names the entity tree (DESIGN.md §3.4), recorder.py writes it (frames.py its camera
streams, draw.py how things look), layout.py is the viewer's blueprint, readback.py reads a
finished file.
"""

from spotgrasp.record.draw import Shape, turn_boxes
from spotgrasp.record.frames import CameraStream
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
from spotgrasp.record.readback import logged_depth, recorded_entity_paths, recorded_timelines
from spotgrasp.record.recorder import Recorder

__all__ = [
    "BASE_GOAL",
    "CameraStream",
    "EE_PATH",
    "GRASP",
    "METADATA",
    "PLOTS",
    "Layout",
    "Recorder",
    "Shape",
    "camera_path",
    "logged_depth",
    "measurement_path",
    "metric_path",
    "recorded_entity_paths",
    "recorded_timelines",
    "turn_boxes",
    "upright_path",
]
