"""Perception: detectors for the wrist and Spot cameras, datasets, localisation, fusion.

The only layer that imports torch. It sees rendered pixels, depth, intrinsics and the camera
poses the robot's own kinematics give; ground truth only labels datasets.
"""
