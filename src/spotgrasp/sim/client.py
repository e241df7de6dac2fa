"""One pybullet simulation, owned by an object rather than by pybullet's global client.

Several `Sim`s live side by side in one process (the world and the planning scene), each with its
own physics server; the renderer is chosen once, when the sim is made, and reported.
"""

from __future__ import annotations

import importlib.util
import logging
from typing import Literal

import pybullet
import pybullet_data
from pybullet_utils.bullet_client import BulletClient

from spotgrasp.sim.egl_shadows import ShadowSwitch
from spotgrasp.sim.native_output import native_output_logged

log = logging.getLogger(__name__)

RendererChoice = Literal["auto", "egl", "tiny"]
GRAVITY = -9.81


class RendererUnavailable(RuntimeError):
    """The EGL renderer was asked for explicitly but could not be loaded."""


class _Client(BulletClient):
    """A BulletClient that binds each pybullet function to its server once: BulletClient binds
    it anew on every call, and a dynamic trial makes about 100 000 of them (issue 25)."""

    def __getattr__(self, name: str):
        attribute = super().__getattr__(name)
        if name != "disconnect":  # BulletClient's own bookkeeping runs when it is called
            self.__dict__[name] = attribute
        return attribute


class Sim:
    """A pybullet physics server with a fixed time step, a clock and a chosen renderer."""

    def __init__(self, *, timestep: float = 1.0 / 240.0, renderer: RendererChoice = "auto"):
        with native_output_logged():  # the physics server's argv[0] line
            self.client = _Client(connection_mode=pybullet.DIRECT)
        self.client.setAdditionalSearchPath(pybullet_data.getDataPath())
        self.client.setGravity(0.0, 0.0, GRAVITY)
        self.client.setTimeStep(timestep)
        self.timestep = timestep
        self.steps = 0
        self._shadow_switch: ShadowSwitch | None = None
        self.renderer = self._load_renderer(renderer)

    @property
    def time(self) -> float:
        """Simulated seconds since the sim was made."""
        return self.steps * self.timestep

    def step(self) -> None:
        self.client.stepSimulation()
        self.steps += 1

    @property
    def render_flag(self) -> int:
        """The `renderer=` argument for getCameraImage."""
        if self.renderer == "egl":
            return pybullet.ER_BULLET_HARDWARE_OPENGL
        return pybullet.ER_TINY_RENDERER

    def draw_shadows(self, shadows: bool) -> None:
        """Ask the next render for shadows or none. TinyRenderer takes getCameraImage's
        argument; EGL takes its own switch (sim/egl_shadows.py), the same for every Sim in the
        process, so it is set before each render."""
        if self._shadow_switch is not None:
            self._shadow_switch.set(shadows)

    def close(self) -> None:
        self._shadow_switch = None  # the plugin may be unmapped once this client is gone
        if self.client._client >= 0:
            with native_output_logged():  # the EGL plugin's farewell
                self.client.disconnect()

    def __enter__(self) -> Sim:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _load_renderer(self, choice: RendererChoice) -> str:
        if choice == "tiny":
            return "tiny"
        spec = importlib.util.find_spec("eglRenderer")
        plugin = -1
        if spec is not None and spec.origin is not None:
            with native_output_logged():  # the EGL plugin's banner
                plugin = self.client.loadPlugin(spec.origin, "_eglRendererPlugin")
        if plugin >= 0:
            self._shadow_switch = ShadowSwitch.find(spec.origin)
            return "egl"
        if choice == "egl":
            raise RendererUnavailable(
                "the EGL renderer could not be loaded (is libegl1 installed?)"
            )
        log.info("EGL renderer unavailable; using TinyRenderer")
        return "tiny"
