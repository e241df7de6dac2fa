"""A stand-in perceiver for tests and benchmarks until the detector and localiser land.

It uses the GROUND-TRUTH segmentation mask of each rendered depth image as a labelled stand-in
for a detector's box: this is a test fixture, never part of src/. Everything after the mask is
what a real perceiver does: the depth pixels under the mask, back-projected with the depth
sensor's intrinsics and the pose the robot's own kinematics give, become the estimate.
"""

from __future__ import annotations

import numpy as np

from spotgrasp.planning.grasps import ObjectEstimate
from spotgrasp.sim.world import World

CAMERAS = ("spot_left", "spot_right", "wrist")
MIN_PIXELS = 30  # fewer masked depth pixels than this is "no detection"


def mask_perceiver(world: World) -> ObjectEstimate | str:
    """The target's depth points from every camera whose mask shows it."""
    body = world.objects[world.scene.target]
    points, seen = [], False
    for camera in CAMERAS:
        frame = world.capture(camera, segmentation=True)
        mask = frame.depth_segmentation == body
        if mask.sum() < MIN_PIXELS:
            continue
        seen = True
        v, u = np.nonzero(mask & (frame.depth_mm > 0))
        if len(u) < MIN_PIXELS:
            continue
        depth = frame.depth_mm[v, u] / 1000.0
        optical = frame.depth_intrinsics.back_project(np.stack([u + 0.5, v + 0.5], 1), depth)
        points.append(frame.depth_pose.apply(optical))
    if not points:
        return "no_depth" if seen else "not_detected"
    cloud = np.concatenate(points)
    covariance = np.cov(cloud.T) / len(cloud) + np.eye(3) * 1e-4
    return ObjectEstimate(np.median(cloud, axis=0), covariance, cloud)
