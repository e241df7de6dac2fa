"""Faults on purpose (scene key `faults`, docs/faults.md): when each of a run's faults strikes,
asked by the parts that suffer it, and what struck.

One plan serves a run. The simulator asks it whether a frame is lost or its depth is dark and
whether Spot's body is pushed; the executor whether a command to Spot is lost and how much
dearer computing is; the detector, wrapped in `blind`, whether it misses the target. Serve-spot
asks it when to take the lease away or cut the connection. Times are on the robot's clock,
from the run's start (`begin`); nothing strikes before it. Random faults draw from their own
stream beside the scene's seed, so a fault leaves every other draw of the scene as it was.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from spotgrasp.config import CameraBlackout, ConfigError, FaultsConfig, FaultWindow

FAULT_STREAM = 1 << 23  # the faults' random stream, beside the scene's seed
STUMBLE_TIME = 0.25  # s a stumble's push lasts: 0.1 m at 0.4 m/s, a misplaced foot's slide
LINK_FAULTS = ("lease_taken", "connection_cut")  # the faults serve-spot enacts


def check_in_process(faults: FaultsConfig) -> None:
    """Refuse a link fault in a run with no link to cut, rather than run without it."""
    for name in LINK_FAULTS:
        if getattr(faults, name) is not None:
            raise ConfigError(
                f"faults.{name}: strikes the link to a Spot served by serve-spot: run the "
                "scene with --spot (bench --faults does), or leave it out"
            )


class FaultPlan:
    """One run's faults: whether each strikes now, and a tally of what struck."""

    def __init__(self, faults: FaultsConfig, seed: int):
        self.faults = faults
        self.start: float | None = None
        self._rng = np.random.default_rng([seed, FAULT_STREAM])
        self._once: dict[str, float] = {}  # a one-off fault: when it struck
        self.struck: dict[str, dict[str, Any]] = {}

    @property
    def names(self) -> tuple[str, ...]:
        """The faults this plan holds."""
        return tuple(name for name, value in self.faults if value is not None)

    def begin(self, now: float) -> None:
        """The run starts now: every fault's time counts from here."""
        self.start = now

    def frame_lost(self, camera: str, now: float) -> bool:
        """A frame of `camera` exposed now never arrives."""
        dropped = self.faults.frames_dropped
        lost = (
            self._started(now)
            and dropped is not None
            and dropped.camera == camera
            and self._rng.random() < dropped.rate
        )
        blackout = self._dark(self.faults.frame_blackout, camera, now)
        return self._tally("frames_dropped", now, lost) or self._tally(
            "frame_blackout", now, blackout
        )

    def depth_lost(self, camera: str, now: float) -> bool:
        """A frame of `camera` exposed now comes without depth."""
        dark = self._dark(self.faults.depth_blackout, camera, now)
        return self._tally("depth_blackout", now, dark)

    def detector_misses(self, now: float) -> bool:
        """The detector misses the target in a frame exposed now."""
        miss = self.faults.detector_miss
        if miss is None or not self._started(now):
            return False
        since = self._elapsed(now) - miss.at_s
        blind = since >= 0.0 and since % miss.every_s < miss.burst_s
        return self._tally("detector_miss", now, blind)

    def command_lost(self, now: float) -> bool:
        """The command to Spot sent now is lost: the first sent after the fault's time."""
        lost = self.faults.command_lost
        due = lost is not None and self._started(now) and self._elapsed(now) >= lost.at_s
        return self._tally("command_lost", now, due and "command_lost" not in self._once)

    def compute_factor(self, now: float) -> float:
        """How many times dearer a computation charged now is."""
        spike = self.faults.latency_spike
        within = self._within(spike, now)
        self._tally("latency_spike", now, within)
        return spike.factor if within else 1.0

    def push(self, now: float, *, walking: bool) -> float:
        """Speed (m/s) at which Spot's body is pushed to its left now: for STUMBLE_TIME, from
        the first moment it walks after the fault's time."""
        stumble = self.faults.stumble
        if stumble is None or not self._started(now):
            return 0.0
        began = self._once.get("stumble")
        if began is None:
            due = walking and self._elapsed(now) >= stumble.at_s
            if not self._tally("stumble", now, due):
                return 0.0
            began = now
        return stumble.push_m / STUMBLE_TIME if now - began < STUMBLE_TIME else 0.0

    def link_fault_due(self, now: float) -> str | None:
        """The link fault (LINK_FAULTS) that strikes now, once."""
        for name in LINK_FAULTS:
            fault = getattr(self.faults, name)
            due = fault is not None and self._started(now) and self._elapsed(now) >= fault.at_s
            if self._tally(name, now, due and name not in self._once):
                return name
        return None

    def blind(self, detect: Callable[..., list], label: str) -> Callable[..., list]:
        """`detect`, missing every `label` box of a frame exposed while the detector misses."""
        if self.faults.detector_miss is None:
            return detect

        def missing(frame, **options) -> list:
            found = detect(frame, **options)
            if self.detector_misses(frame.time):
                return [d for d in found if d.label != label]
            return found

        return missing

    def summary(self) -> dict[str, dict[str, Any]]:
        """What struck: per fault, when first (s from the run's start) and how often."""
        return {name: dict(tally) for name, tally in self.struck.items()}

    def _started(self, now: float) -> bool:
        return self.start is not None and now >= self.start

    def _elapsed(self, now: float) -> float:
        return now - (self.start or 0.0)

    def _within(self, window: FaultWindow | None, now: float) -> bool:
        if window is None or not self._started(now):
            return False
        return window.at_s <= self._elapsed(now) < window.at_s + window.duration_s

    def _dark(self, blackout: CameraBlackout | None, camera: str, now: float) -> bool:
        return blackout is not None and blackout.camera == camera and self._within(blackout, now)

    def _tally(self, name: str, now: float, struck: bool) -> bool:
        """Count a strike of `name` now (if `struck`); `struck`."""
        if struck:
            self._once.setdefault(name, now)
            tally = self.struck.setdefault(name, {"first_s": round(self._elapsed(now), 3)})
            tally["count"] = tally.get("count", 0) + 1
        return struck
