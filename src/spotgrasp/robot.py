"""The robot the strategies drive (DESIGN §1): Spot's base and body cameras, the Kinova arm, its
gripper and wrist camera, and the clock they run on.

`Robot` is a protocol: the simulation implements it in-process (sim/simulated.py), and over
Spot's own SDK (spot/ with bosdyn-client, its arm half and clock from the simulator's service
when the Spot is `spotgrasp serve-spot`). Tasks import the robot's vocabulary from here: the
values it hands out (frames, statuses, trajectories), its model (the arm's chain, named arm
poses, the cameras' mounting and ranges, Spot's velocity limits and footprint), never the
simulator itself.

The clock: `time` is the robot's seconds; `step()` lets one control period pass (the simulation
steps physics, a real robot would sleep until the next tick). Every command holds until the
next one: the arm half is shaped for a joint-speed driver (Kinova's `SendJointSpeedsCommand`),
`servo_arm` being one tick's joint target and speeds.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np

from spotgrasp.geometry import SE2, Pose
from spotgrasp.sim.avoidance import BODY_HALF_LENGTH, BODY_HALF_WIDTH, Keepout
from spotgrasp.sim.base_controller import NEAR_DISTANCE, BaseLimits, BaseStatus
from spotgrasp.sim.cameras import CAMERA_NAMES, CAMERAS, CameraFrame, CameraName, FrameLost
from spotgrasp.sim.kinematics import ArmChain, load_arm_chain
from spotgrasp.sim.robot import (
    DEFAULT_BASE_LIMITS,
    HOME_POSE,
    LOOK_CLOSE_POSE,
    LOOK_FAR_POSE,
    LOOK_NEAR_POSE,
    LOOK_POSE,
    ArmTrajectory,
    JointLimits,
    SimDiverged,
)

__all__ = [
    "BODY_HALF_LENGTH",
    "BODY_HALF_WIDTH",
    "CAMERAS",
    "CAMERA_NAMES",
    "DEFAULT_BASE_LIMITS",
    "HOME_POSE",
    "LOOK_CLOSE_POSE",
    "LOOK_FAR_POSE",
    "LOOK_NEAR_POSE",
    "LOOK_POSE",
    "NEAR_DISTANCE",
    "ArmChain",
    "ArmTrajectory",
    "BaseLimits",
    "BaseStatus",
    "CameraFrame",
    "CameraName",
    "FrameLost",
    "JointLimits",
    "Keepout",
    "Robot",
    "RobotLost",
    "SimDiverged",
    "load_arm_chain",
]


class RobotLost(RuntimeError):
    """The robot can no longer be driven (connection dropped, lease or e-stop lost): Spot was
    told to stop where it could be, and the run ends with `reason` as its failure."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


class Robot(Protocol):
    """Spot + Kinova as a strategy sees them. Poses are in the odom frame."""

    # --- the clock ----------------------------------------------------------------------
    @property
    def time(self) -> float:
        """The robot's clock (s); what every latency and timeout is measured on."""
        ...

    @property
    def timestep(self) -> float:
        """One control period (s): what `step()` lets pass."""
        ...

    @property
    def steps(self) -> int:
        """Control periods since the robot started (a servo running every N ticks counts them)."""
        ...

    def step(self) -> None:
        """Let one control period pass under the last commands."""
        ...

    # --- Spot's base ----------------------------------------------------------------------
    def base_pose(self) -> SE2:
        """Odometry, planar: odom -> body on the floor."""
        ...

    def body_pose(self) -> Pose:
        """Odometry, 6-DoF: odom -> body, the gait's sway included."""
        ...

    def base_velocity_odom(self) -> np.ndarray:
        """Measured (vx, vy, yaw rate) in the odom frame."""
        ...

    def command_base_goal(self, goal: SE2) -> None:
        """Walk to an SE(2) goal in odom, within Spot's velocity limits."""
        ...

    def command_base_velocity(self, velocity: tuple[float, float, float], duration: float) -> None:
        """Body-frame (forward, left, yaw rate) for `duration` s, then stop."""
        ...

    def stop_base(self) -> None:
        """Stop where Spot is (braking within its limits)."""
        ...

    def base_status(self) -> BaseStatus:
        """The last goal's trajectory feedback; IDLE after a velocity command or a stop."""
        ...

    def keep_clear_of(self, keepouts: Sequence[Keepout]) -> None:
        """What the robot's cameras perceive besides the target, for Spot's own obstacle
        avoidance to keep its body clear of (sim/avoidance.py). The real Spot sees for itself
        and its SDK takes no obstacles: over it this is the simulator's extension."""
        ...

    # --- cameras (Spot's front ones and the wrist's) --------------------------------------
    def capture(
        self, camera: CameraName, *, segmentation: bool = False, zoom: float = 1.0
    ) -> CameraFrame:
        """One frame now, with its intrinsics and the poses the robot's kinematics give.
        `zoom`: the image at that many times the detector's size (a searching look);
        `segmentation`: ground-truth masks, which only a simulation has (oracle boxes)."""
        ...

    # --- the arm --------------------------------------------------------------------------
    @property
    def arm_limits(self) -> JointLimits: ...

    def arm_positions(self) -> np.ndarray: ...

    def command_arm(self, trajectory: ArmTrajectory) -> None:
        """Track a joint trajectory from now."""
        ...

    def move_arm_to(self, goal: tuple[float, ...] | np.ndarray) -> ArmTrajectory:
        """A smooth joint move within the velocity limits; the trajectory it follows."""
        ...

    def servo_arm(self, position: np.ndarray, velocity: np.ndarray) -> None:
        """One closed-loop tick: joint speeds `velocity` towards `position`."""
        ...

    def arm_done(self) -> bool:
        """The last trajectory has run its course."""
        ...

    # --- the gripper ----------------------------------------------------------------------
    def open_gripper(self) -> None: ...

    def close_gripper(self, force: float) -> None:
        """Close until the fingers meet something and press it with `force` N."""
        ...

    def gripper_opening(self) -> float:
        """Distance between the finger pads (m)."""
        ...
