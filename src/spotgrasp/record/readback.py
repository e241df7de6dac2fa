"""Reading a finished .rrd back: what tests and tools ask of a recording."""

from __future__ import annotations

import os
from dataclasses import dataclass

import cv2
import numpy as np
from rerun.chunk import RrdReader

_DEPTH = "EncodedDepthImage"


@dataclass(frozen=True)
class LoggedDepth:
    """One logged depth image as the viewer reads it: pixels in the logged unit, `meter` of
    them to a metre, and the range its colour map spans (in the same unit)."""

    sim_time: float
    pixels: np.ndarray
    meter: float
    depth_range: tuple[float, float]


def recorded_entity_paths(path: str | os.PathLike[str]) -> set[str]:
    """Entity paths (without the leading '/') that hold data in a finished .rrd file."""
    schema = RrdReader(path).store().schema()
    return {entity.lstrip("/") for entity in schema.entity_paths()}


def recorded_timelines(path: str | os.PathLike[str]) -> set[str]:
    """Names of the timelines in a finished .rrd file (Rerun adds its own `log_time`)."""
    return {column.name for column in RrdReader(path).store().schema().index_columns()}


def logged_depth(path: str | os.PathLike[str], entity: str) -> list[LoggedDepth]:
    """Every depth image logged at `entity` (PNG-encoded, as the recorder writes them)."""
    images = []
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        if chunk.entity_path.lstrip("/") != entity or f"{_DEPTH}:blob" not in batch.schema.names:
            continue
        times = batch.column("sim_time").cast("int64").to_numpy() / 1e9
        columns = [
            batch.column(f"{_DEPTH}:{c}").to_pylist() for c in ("blob", "meter", "depth_range")
        ]
        for time, blob, meter, depth_range in zip(times, *columns, strict=True):
            png = np.frombuffer(bytes(blob[0]), dtype=np.uint8)
            pixels = cv2.imdecode(png, cv2.IMREAD_UNCHANGED)
            images.append(LoggedDepth(float(time), pixels, meter[0], tuple(depth_range[0])))
    return sorted(images, key=lambda image: image.sim_time)
