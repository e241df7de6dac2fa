"""Perception: what the robot's cameras tell it, in four parts changed apart: detection/ (the
network, its training, evaluation and export), datasets/ (rendered and real), localisation/
(boxes and depth to odom-frame estimates, fused) and maps/ (the other things in view); types.py
holds what they pass each other.

The only layer that imports torch. It sees rendered pixels, depth, intrinsics and the camera
poses the robot's own kinematics give; ground truth only labels datasets.
"""
