"""A stand-in perceiver for tests: oracle boxes from the GROUND-TRUTH segmentation masks in
place of the detector, then the real localiser and fusion (tasks/perceive.py). A test fixture,
never part of what the robot runs: it isolates grasping from detection.
"""

from __future__ import annotations

from spotgrasp.perception.detection.oracle import oracle_detector
from spotgrasp.planning.grasps import ObjectEstimate
from spotgrasp.record import Recorder
from spotgrasp.sim.simulated import SimulatedRobot
from spotgrasp.tasks.perceive import DetectingPerceiver


def mask_perceiver(robot: SimulatedRobot, target_class: str) -> ObjectEstimate | str:
    """The target located and fused from every camera's oracle box, or why not."""
    oracle = oracle_detector(robot.world)
    perceiver = DetectingPerceiver(oracle, recorder=Recorder.disabled(), masks=True)
    return perceiver(robot, target_class)
