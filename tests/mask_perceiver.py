"""A stand-in perceiver for tests: oracle boxes from the GROUND-TRUTH segmentation masks in
place of the detector, then the real localiser and fusion (tasks/perceive.py). A test fixture,
never part of what the robot runs: it isolates grasping from detection.
"""

from __future__ import annotations

from spotgrasp.perception.oracle import oracle_detector
from spotgrasp.planning.grasps import ObjectEstimate
from spotgrasp.record import Recorder
from spotgrasp.sim.world import World
from spotgrasp.tasks.perceive import DetectingPerceiver


def mask_perceiver(world: World) -> ObjectEstimate | str:
    """The target located and fused from every camera's oracle box, or why not."""
    perceiver = DetectingPerceiver(oracle_detector(world), recorder=Recorder.disabled(), masks=True)
    return perceiver(world)
