"""Turning the wrist camera to centre a target the image border cuts, with Spot standing.

The continuous grasp gazes at its target while it walks (strategies/arm.py): the tool turned
by the smallest rotation that points the camera at the estimate (`planning.servo.gaze_target`),
tracked by `servo.solve_near`. Standing, the same gaze is solved to convergence and moved to: a
view that cuts the target is measured (the localiser takes a cut box), the arm turns to that
estimate, and the command localises from the view that holds it whole. Each step turns the tool
about where it is now, not about the look pose's tool: in the look pose the elbow is 0.1 rad from
its limit, which holds the camera's position fixed 8 deg short of a bear at the top edge.
"""

from __future__ import annotations

import logging

import numpy as np

from spotgrasp.perception.localisation.fusion import ObjectTrack, best_measurement
from spotgrasp.perception.localisation.localise import LocaliserConfig
from spotgrasp.perception.types import DetectFn
from spotgrasp.planning import ik, servo
from spotgrasp.robot import Robot, load_arm_chain
from spotgrasp.tasks.execution import let_pass

log = logging.getLogger(__name__)

MAX_TURNS = 3  # a turn aims by an estimate from a cut view; one more refines it from a better one
SETTLE_S = 0.3  # after the arm's move, before the next frame: the arm's controller settles
GAZE_STEPS = 20  # solve_near calls; from the look pose to a bear at the image's edge takes ~10
MAX_POINTING_ERROR = np.radians(1.0)  # the camera's axis from the point, after the steps


class WristGaze:
    """Points the wrist camera (it looks along the tool's z) at odom points."""

    def __init__(self, robot: Robot):
        self.robot = robot
        self.chain = load_arm_chain()
        self.limits = ik.planning_limits(robot.arm_limits)

    def turn_to(self, point_odom: np.ndarray) -> bool:
        """Move the arm until the camera looks at `point_odom`; False when its joints cannot."""
        robot = self.robot
        point = robot.body_pose().inverse().apply(point_odom)
        q = robot.arm_positions()
        for _ in range(GAZE_STEPS):
            tool = ik.forward(self.chain, q)
            q = servo.solve_near(self.chain, q, servo.gaze_target(tool, point), self.limits)
        tool = ik.forward(self.chain, q)
        wanted = (point - tool[:3, 3]) / np.linalg.norm(point - tool[:3, 3])
        if np.arccos(np.clip(tool[:3, 2] @ wanted, -1.0, 1.0)) > MAX_POINTING_ERROR:
            return False
        trajectory = robot.move_arm_to(q)
        let_pass(robot, trajectory.duration + SETTLE_S)
        return True


def centre_target(
    robot: Robot,
    detect: DetectFn,
    track: ObjectTrack,
    localiser: LocaliserConfig,
    *,
    masks: bool = False,
) -> list[dict]:
    """Turn the wrist camera until the target's box no longer touches the image border (at most
    MAX_TURNS times); one entry per turn: the borders that cut it and where it was aimed. Each
    cut view's measurement (its covariance wide along what the border hides) is fused into
    `track` and the turn aims at the track. The turn is for the detector and the grasp (a whole
    bear); measured over 6 scenes 4.1-4.7 m away, the centred view fused with the cut one
    localised no better than the cut one alone (median 4.2 vs 3.3 cm: at that range a pixel of
    the box's bottom is ~3 cm of floor)."""
    gaze = WristGaze(robot)
    turns: list[dict] = []
    for _ in range(MAX_TURNS):
        frame = robot.capture("wrist", segmentation=masks)
        measurement = best_measurement(frame, detect(frame), track, localiser)
        if measurement is None or not measurement.cut_by:
            break
        track.update(measurement)
        aim = track.position
        if not gaze.turn_to(aim):
            log.info("gaze: no arm pose looks at %s", np.round(aim, 3))
            break
        turns.append(
            {"cut_by": list(measurement.cut_by), "aimed_at_odom": np.round(aim, 4).tolist()}
        )
    return turns
