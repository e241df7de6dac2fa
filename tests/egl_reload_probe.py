"""Run by tests/test_cameras.py in a process of its own: the wrist image of a scene, rendered
before and after the EGL plugin is unloaded and loaded again at another address, must be the
same. Exits 77, saying why, where that cannot be set up here (no EGL; a plugin that stays
loaded, so the switch can never go stale; no way to hold its old place)."""

from __future__ import annotations

import ctypes
import importlib.util
import mmap
import sys
from pathlib import Path

import numpy as np

from spotgrasp.config import load_scene
from spotgrasp.perception.detection.detector import Detector
from spotgrasp.sim.egl_shadows import mapped_span
from spotgrasp.sim.world import World

NOT_AVAILABLE = 77
MAP_FIXED_NOREPLACE = 0x100000  # Linux 4.17+: fail rather than replace a mapping


def not_available(reason: str) -> None:
    print(reason)
    sys.exit(NOT_AVAILABLE)


def wrist_image(scene, plugin: Path) -> tuple[np.ndarray, tuple[int, int]]:
    with World(scene) as world:
        if world.sim.renderer != "egl":
            not_available("the EGL renderer is not available here")
        return world.capture("wrist").image, mapped_span(plugin)


def hold(span: tuple[int, int]) -> None:
    """Map anonymous memory over `span`, so that the plugin's next load goes elsewhere."""
    libc = ctypes.CDLL(None, use_errno=True)
    libc.mmap.restype = ctypes.c_void_p
    libc.mmap.argtypes = [ctypes.c_void_p, ctypes.c_size_t] + [ctypes.c_int] * 3 + [ctypes.c_long]
    flags = mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS | MAP_FIXED_NOREPLACE
    protection = mmap.PROT_READ | mmap.PROT_WRITE
    held = libc.mmap(span[0], span[1] - span[0], protection, flags, -1, 0)
    if held != span[0]:
        not_available(f"could not hold the plugin's old place (errno {ctypes.get_errno()})")


def main(scene_file: str) -> None:
    spec = importlib.util.find_spec("eglRenderer")
    if spec is None or spec.origin is None:
        not_available("pybullet has no EGL plugin here")
    plugin = Path(spec.origin).resolve()
    # With a detector loaded, as in every benchmark worker, closing the last EGL world unloads
    # the plugin (without one, this build keeps it loaded).
    Detector.load("wrist")
    scene = load_scene(scene_file)
    first, old_place = wrist_image(scene, plugin)
    if mapped_span(plugin) is not None:
        not_available("closing the last EGL world left the plugin loaded")
    hold(old_place)
    again, new_place = wrist_image(scene, plugin)
    assert new_place[0] != old_place[0], "the plugin came back to its old place"
    changed = np.count_nonzero(first != again)
    assert changed == 0, f"{changed} values differ after the plugin moved"


if __name__ == "__main__":
    main(sys.argv[1])
