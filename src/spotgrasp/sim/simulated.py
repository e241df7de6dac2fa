"""The simulation as the `Robot` the strategies drive (spotgrasp/robot.py): Spot, the arm and
their cameras in a `World`, its physics stepped one control period at a time."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from spotgrasp.geometry import SE2, Pose
from spotgrasp.sim.avoidance import Keepout
from spotgrasp.sim.base_controller import BaseStatus
from spotgrasp.sim.cameras import CameraFrame, CameraName
from spotgrasp.sim.robot import ArmTrajectory, JointLimits
from spotgrasp.sim.world import World


class SimulatedRobot:
    """Implements `Robot` over a world: what the robot itself can sense and do, no ground truth
    (except segmentation masks when asked, for oracle boxes)."""

    def __init__(self, world: World):
        self._world = world
        self._robot = world.robot

    @property
    def world(self) -> World:
        """The simulation behind the robot: for ground-truth test fixtures (oracle boxes), never
        for a strategy."""
        return self._world

    # --- the clock ----------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self._world.time

    @property
    def timestep(self) -> float:
        return self._world.sim.timestep

    @property
    def steps(self) -> int:
        return self._world.sim.steps

    def step(self) -> None:
        self._world.step()

    # --- Spot's base ----------------------------------------------------------------------
    def base_pose(self) -> SE2:
        return self._robot.base_pose()

    def body_pose(self) -> Pose:
        return self._robot.body_pose()

    def base_velocity_odom(self) -> np.ndarray:
        return self._robot.base_velocity_odom()

    def command_base_goal(self, goal: SE2) -> None:
        self._robot.command_base_goal(goal)

    def command_base_velocity(self, velocity: tuple[float, float, float], duration: float) -> None:
        self._robot.command_base_velocity(velocity, duration)

    def stop_base(self) -> None:
        self._robot.command_base_velocity((0.0, 0.0, 0.0), math.inf)

    def base_status(self) -> BaseStatus:
        return self._robot.base_status()

    def keep_clear_of(self, keepouts: Sequence[Keepout]) -> None:
        self._robot.keep_clear_of(keepouts)

    # --- cameras --------------------------------------------------------------------------
    def capture(
        self, camera: CameraName, *, segmentation: bool = False, zoom: float = 1.0
    ) -> CameraFrame:
        return self._world.capture(camera, segmentation=segmentation, zoom=zoom)

    # --- the arm and gripper --------------------------------------------------------------
    @property
    def arm_limits(self) -> JointLimits:
        return self._robot.arm_limits

    def arm_positions(self) -> np.ndarray:
        return self._robot.arm_positions()

    def command_arm(self, trajectory: ArmTrajectory) -> None:
        self._robot.command_arm(trajectory)

    def move_arm_to(self, goal: tuple[float, ...] | np.ndarray) -> ArmTrajectory:
        return self._robot.move_arm_to(goal)

    def servo_arm(self, position: np.ndarray, velocity: np.ndarray) -> None:
        self._robot.servo_arm(position, velocity)

    def arm_done(self) -> bool:
        return self._robot.arm_done()

    def open_gripper(self) -> None:
        self._robot.open_gripper()

    def close_gripper(self, force: float) -> None:
        self._robot.close_gripper(force)

    def gripper_opening(self) -> float:
        return self._robot.gripper_opening()
