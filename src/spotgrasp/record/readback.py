"""Reading a finished .rrd back: what tests and tools ask of a recording."""

from __future__ import annotations

import os

from rerun.chunk import RrdReader


def recorded_entity_paths(path: str | os.PathLike[str]) -> set[str]:
    """Entity paths (without the leading '/') that hold data in a finished .rrd file."""
    schema = RrdReader(path).store().schema()
    return {entity.lstrip("/") for entity in schema.entity_paths()}


def recorded_timelines(path: str | os.PathLike[str]) -> set[str]:
    """Names of the timelines in a finished .rrd file (Rerun adds its own `log_time`)."""
    return {column.name for column in RrdReader(path).store().schema().index_columns()}
