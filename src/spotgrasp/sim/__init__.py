"""The simulator: pybullet world, robot, cameras; everything above talks to it, not to pybullet."""
