"""The simulator: pybullet world, robot, cameras; everything above talks to it, not to pybullet."""

from spotgrasp.sim.native_output import native_output_logged

with native_output_logged():  # its build-time banner, printed once, on first import
    import pybullet  # noqa: F401
