"""The simulated robot: Spot's black-box base, the Kinova Gen3 arm and the parallel gripper.

One multibody from our own URDF (assets/spot_kinova.urdf, numbers in docs/robot.md). The base
rides three virtual planar joints driven by `BaseController`, and three virtual sway joints
(heave, pitch, roll) between them and the body, driven by the gait (sim/gait.py): while Spot
walks, the body and everything on it (arm, cameras, gripper) sway. The arm tracks joint
trajectories with the Kinova's velocity and torque limits; the fingers close under a force
limit. Odometry is the true body pose, as the report found Spot's to be, unless the scene's
`noise.odometry_drift` makes it drift as Spot walks (sim/odometry.py): `base_pose()` its planar
part (what goals are given in), `body_pose()` the whole 6-DoF odom -> body transform,
its camera frames posed so (World.capture); `link_pose()` is the truth.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import pybullet

from spotgrasp.faults import FaultPlan
from spotgrasp.geometry import SE2, Pose
from spotgrasp.sim.avoidance import Keepout
from spotgrasp.sim.base_controller import BaseController, BaseLimits, BaseStatus, TrackingNoise
from spotgrasp.sim.client import Sim
from spotgrasp.sim.gait import Gait
from spotgrasp.sim.odometry import Odometry

ODOMETRY_STREAM = 1 << 22  # the odometry's random stream, beside the scene's seed
URDF_PATH = Path(str(resources.files("spotgrasp") / "assets" / "spot_kinova.urdf"))
ARM_JOINTS = tuple(f"joint_{i}" for i in range(1, 8))
FINGER_JOINTS = ("left_finger_joint", "right_finger_joint")
BASE_JOINTS = ("base_x", "base_y", "base_yaw")
SWAY_JOINTS = ("base_heave", "base_pitch", "base_roll")  # in the order of `Sway.as_array()`
BODY_LINK, TOOL_LINK = "body", "tool_frame"
# The links that may touch the target while grasping (the approach and lift segments)
FINGER_LINKS = ("left_finger_link", "right_finger_link")
GRIPPER_LINKS = ("gripper_base_link", *FINGER_LINKS)
# The hand: the gripper and the wrist link it is mounted on, whose camera housing a bear's head
# brushes while the fingers hold its body (a static grasp 0.6 m ahead lifted the bear 0.175 m
# and held it 1.5 s so). The world's judge counts a target touched by these alone as held.
HAND_LINKS = ("bracelet_link", "end_effector_link", *GRIPPER_LINKS)
# the virtual chain (planar and sway) and the body
BASE_LINKS = (
    "odom",
    "base_x_link",
    "base_y_link",
    "base_yaw_link",
    "base_heave_link",
    "base_pitch_link",
    BODY_LINK,
)

HOME_POSE = (0.0, 0.26, math.pi, -2.27, 0.0, 0.96, math.pi / 2)  # FACTS §1
# Folded arm, wrist camera pitched 27 deg down: it sees the floor from 1.54 m to 5.4 m ahead of
# Spot's centre (checked by forward kinematics with the colour camera's 31 deg vertical FOV).
LOOK_POSE = (0.0, -0.9, math.pi, -2.55, 0.0, -0.4, math.pi / 2)
# The same, pitched 33 deg further down: it sees a bear from 0.6 m to 1.2 m ahead of Spot's
# centre, where the grasp happens (checked against the bear's segmentation mask).
LOOK_NEAR_POSE = (0.0, -0.9, math.pi, -2.55, 0.0, -1.0, math.pi / 2)
# The elbow opened 14 deg and the wrist pitched 17 deg further down: a bear in front of the nose
# (0.6 m ahead of Spot's centre), which LOOK_NEAR_POSE cuts at the image's bottom edge and the
# front cameras see too close for depth (checked against the segmentation mask; the wrist
# pitched alone would fold the gripper into the upper arm).
LOOK_CLOSE_POSE = (0.0, -0.9, math.pi, -2.3, 0.0, -1.3, math.pi / 2)
# Pitched 14 deg up from LOOK_POSE: a whole bear from 2.5 m to beyond 5 m is in view (at 4.7 m
# LOOK_POSE cuts its top off; checked against the segmentation mask).
LOOK_FAR_POSE = (0.0, -0.9, math.pi, -2.55, 0.0, -0.15, math.pi / 2)
ARM_POSES = {"home": HOME_POSE, "look": LOOK_POSE}

BASE_MOTOR_FORCE = 1e5  # N (N m): the base and its sway follow their commands exactly
WALKING_SPEED = 0.1  # m/s commanded: Spot walks (a stumble strikes only then)
ARM_MOVING_SPEED = 0.05  # rad/s: faster than this, the arm's motion disturbs Spot's walk
ARM_TIMING_SPEED = 0.5  # fraction of the joint velocity limit a `move_arm_to` plans with
MAX_GRIP_FORCE, MIN_GRIP_FORCE = 235.0, 20.0  # N, 2F-85 class (FACTS §1)
FINGER_SPEED = 0.075  # m/s per finger: 0.15 m/s closing speed (FACTS §1)
FINGER_OPEN = 0.0425  # m per finger: 0.085 m stroke (FACTS §1)
DEFAULT_BASE_LIMITS = BaseLimits()


class SimDiverged(RuntimeError):
    """The physics produced non-finite states (a solver blow-up): the run cannot go on."""


@dataclass(frozen=True)
class JointLimits:
    """Limits read from the URDF, so it stays the one source of the numbers."""

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


@dataclass(frozen=True)
class ArmTrajectory:
    """Joint positions (N x 7) at times (N) relative to its start; linear between samples."""

    times: np.ndarray
    positions: np.ndarray

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity at time t (held at the ends)."""
        t = float(np.clip(t, self.times[0], self.times[-1]))
        i = int(np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2))
        span = self.times[i + 1] - self.times[i]
        step = self.positions[i + 1] - self.positions[i]
        # repeated samples (a zero-length segment) hold still: 0/0 would send NaN to the motors
        velocity = step / span if span > 0.0 else np.zeros_like(step)
        position = self.positions[i] + velocity * (t - self.times[i])
        at_end = t >= self.times[-1]
        return position, np.zeros_like(velocity) if at_end else velocity

    @property
    def duration(self) -> float:
        return float(self.times[-1] - self.times[0])


def smooth_trajectory(
    start: np.ndarray, goal: np.ndarray, duration: float, samples: int = 50
) -> ArmTrajectory:
    """A rest-to-rest minimum-jerk move in joint space."""
    s = np.linspace(0.0, 1.0, samples)
    blend = 10 * s**3 - 15 * s**4 + 6 * s**5
    return ArmTrajectory(s * duration, start + np.outer(blend, goal - start))


def _joint_limits(infos: list[tuple]) -> JointLimits:
    """pybullet reports continuous joints with lower > upper; they are unbounded."""
    lower = np.array([i[8] if i[8] <= i[9] else -np.inf for i in infos])
    upper = np.array([i[9] if i[8] <= i[9] else np.inf for i in infos])
    return JointLimits(
        lower, upper, np.array([i[11] for i in infos]), np.array([i[10] for i in infos])
    )


class SimRobot:
    """Spot + Kinova in a `Sim`; call `control()` once before every physics step."""

    def __init__(
        self,
        sim: Sim,
        *,
        base: SE2,
        arm: tuple[float, ...],
        tracking_noise: TrackingNoise,
        rng: np.random.Generator,
        seed: int = 0,
        limits: BaseLimits = DEFAULT_BASE_LIMITS,
        tracking_scale: float = 1.0,
        sway: float = 1.0,
        odometry_drift: float = 0.0,
        faults: FaultPlan | None = None,
    ):
        self.sim = sim
        self.faults = faults
        client = sim.client
        self.body = client.loadURDF(
            str(URDF_PATH), useFixedBase=True, flags=pybullet.URDF_USE_INERTIA_FROM_FILE
        )
        infos = [client.getJointInfo(self.body, i) for i in range(client.getNumJoints(self.body))]
        self._joint = {info[1].decode(): info[0] for info in infos}
        self.links = {info[12].decode(): info[0] for info in infos}
        self.links["odom"] = -1
        self._arm = [self._joint[name] for name in ARM_JOINTS]
        self._fingers = [self._joint[name] for name in FINGER_JOINTS]
        self._base = [self._joint[name] for name in BASE_JOINTS]
        self._sway = [self._joint[name] for name in SWAY_JOINTS]
        self.arm_limits = _joint_limits([infos[j] for j in self._arm])
        self.base_links = tuple(self.links[name] for name in BASE_LINKS)
        self.base_controller = BaseController(limits, tracking_noise, rng, scale=tracking_scale)
        self.gait = Gait(sway)
        # its own stream: a drift leaves every other draw of the scene as it was
        self.odometry = Odometry(
            odometry_drift, np.random.default_rng([seed, ODOMETRY_STREAM]), base
        )
        self._arm_trajectory: ArmTrajectory | None = None
        self._arm_trajectory_start = 0.0
        self._grip_force = MAX_GRIP_FORCE
        self._finger_target = FINGER_OPEN
        for joint, value in zip(self._base, (base.x, base.y, base.yaw), strict=True):
            client.resetJointState(self.body, joint, value)
        for joint, value in zip(self._arm, arm, strict=True):
            client.resetJointState(self.body, joint, value)
        for joint in self._fingers:
            client.resetJointState(self.body, joint, FINGER_OPEN)
        self._arm_hold = np.asarray(arm, dtype=float)
        self._arm_servo_velocity = np.zeros(len(self._arm))

    def reset_pose(self, base: SE2, arm: tuple[float, ...] | np.ndarray) -> None:
        """Teleport the base and arm (no physics): for rendering many views of one scene when
        generating datasets, never during a run."""
        client = self.sim.client
        for joint, value in zip(self._base, (base.x, base.y, base.yaw), strict=True):
            client.resetJointState(self.body, joint, value)
        for joint in self._sway:
            client.resetJointState(self.body, joint, 0.0)
        for joint, value in zip(self._arm, arm, strict=True):
            client.resetJointState(self.body, joint, float(value))
        self._arm_trajectory = None
        self._arm_hold = np.asarray(arm, dtype=float)
        self._arm_servo_velocity = np.zeros(len(self._arm))

    # --- base ---------------------------------------------------------------------------------
    def true_base_pose(self) -> SE2:
        """The body's true position on the floor and heading (world frame): for the judge's and
        the recordings' truth, and the motors."""
        x, y, yaw = (s[0] for s in self.sim.client.getJointStates(self.body, self._base))
        return SE2(x, y, yaw)

    def true_base_speed(self) -> float:
        """The body's true speed over the floor (m/s): for the judge's record."""
        vx, vy = (s[1] for s in self.sim.client.getJointStates(self.body, self._base[:2]))
        return math.hypot(vx, vy)

    def base_pose(self) -> SE2:
        """Odometry, planar: the body's position on the floor and heading (odom frame)."""
        return self.odometry.planar(self.true_base_pose())

    def body_pose(self) -> Pose:
        """Odometry, whole: the body's 6-DoF pose in the odom frame (Spot's odom_T_body),
        sway included. What the arm's base frame is, for a servo on the move."""
        return self.odometry.pose(self.link_pose(BODY_LINK))

    def base_velocity_odom(self) -> np.ndarray:
        """Measured (vx, vy, yaw rate) in the odom frame."""
        states = self.sim.client.getJointStates(self.body, self._base)
        return self.odometry.velocity(np.array([s[1] for s in states]))

    def command_base_goal(self, goal: SE2) -> None:
        self.base_controller.command_goal(goal, self.base_pose())

    def command_base_velocity(self, velocity: tuple[float, float, float], duration: float) -> None:
        self.base_controller.command_velocity(velocity, duration, self.base_pose())

    def base_status(self) -> BaseStatus:
        return self.base_controller.status(self.base_pose())

    def keep_clear_of(self, keepouts: Sequence[Keepout]) -> None:
        """The objects Spot's cameras perceive, for its own obstacle avoidance (sim/avoidance.py):
        it walks round them, whatever it is commanded."""
        self.base_controller.keepouts = tuple(keepouts)

    # --- arm ----------------------------------------------------------------------------------
    def arm_positions(self) -> np.ndarray:
        return np.array([s[0] for s in self.sim.client.getJointStates(self.body, self._arm)])

    def arm_velocities(self) -> np.ndarray:
        return np.array([s[1] for s in self.sim.client.getJointStates(self.body, self._arm)])

    def command_arm(self, trajectory: ArmTrajectory) -> None:
        """Start tracking a joint trajectory now."""
        if not (np.all(np.isfinite(trajectory.positions)) and np.isfinite(trajectory.duration)):
            raise SimDiverged("a non-finite arm trajectory: the simulation has diverged")
        self._arm_servo_velocity = np.zeros(len(self._arm))
        self._arm_trajectory = trajectory
        self._arm_trajectory_start = self.sim.time

    def move_arm_to(self, goal: tuple[float, ...] | np.ndarray) -> ArmTrajectory:
        """A smooth move to `goal`, timed so that no joint exceeds its velocity limit."""
        start = self.arm_positions()
        delta = np.abs(np.asarray(goal) - start)
        # minimum jerk peaks at 1.875 x the mean speed
        duration = max(
            float(np.max(1.875 * delta / (ARM_TIMING_SPEED * self.arm_limits.velocity))), 0.1
        )
        trajectory = smooth_trajectory(start, np.asarray(goal, dtype=float), duration)
        self.command_arm(trajectory)
        return trajectory

    def servo_arm(self, position: np.ndarray, velocity: np.ndarray) -> None:
        """Track a joint target that the caller updates every control tick (closed loop)."""
        self._arm_trajectory = None
        self._arm_hold = np.asarray(position, dtype=float)
        self._arm_servo_velocity = np.asarray(velocity, dtype=float)

    def arm_done(self) -> bool:
        trajectory = self._arm_trajectory
        return (
            trajectory is None or self.sim.time - self._arm_trajectory_start >= trajectory.duration
        )

    # --- gripper ------------------------------------------------------------------------------
    def set_pad_friction(self, friction: float) -> None:
        """The finger pads' lateral friction (the URDF's is the scene's default)."""
        for link in self._fingers:  # a finger joint's child link has the joint's index
            self.sim.client.changeDynamics(self.body, link, lateralFriction=friction)

    def open_gripper(self) -> None:
        self._finger_target = FINGER_OPEN

    def close_gripper(self, force: float = MAX_GRIP_FORCE) -> None:
        """Close until the fingers meet something and press it with `force` newtons."""
        self._grip_force = float(np.clip(force, MIN_GRIP_FORCE, MAX_GRIP_FORCE))
        self._finger_target = 0.0

    def gripper_opening(self) -> float:
        """Distance between the finger pads (m)."""
        return float(sum(s[0] for s in self.sim.client.getJointStates(self.body, self._fingers)))

    def gripper_force(self) -> float:
        """The force each finger's motor applies (N, mean of the two), as the gripper reports it."""
        states = self.sim.client.getJointStates(self.body, self._fingers)
        return float(np.mean([abs(s[3]) for s in states]))

    # --- frames -------------------------------------------------------------------------------
    def link_pose(self, link: str) -> Pose:
        """The URDF frame of a link in the world frame: the truth (odometry's is
        `self.odometry.pose` of it)."""
        index = self.links[link]
        if index < 0:
            position, quaternion = self.sim.client.getBasePositionAndOrientation(self.body)
            return Pose(position, quaternion)
        state = self.sim.client.getLinkState(self.body, index, computeForwardKinematics=True)
        return Pose(state[4], state[5])

    def link_poses(self, links: tuple[str, ...]) -> dict[str, Pose]:
        return {link: self.link_pose(link) for link in links}

    # --- control loop -------------------------------------------------------------------------
    def control(self, dt: float) -> None:
        """Set every motor for the next physics step."""
        self._control_base(dt)
        self._control_arm()
        self._control_fingers()

    def _control_base(self, dt: float) -> None:
        pose = self.true_base_pose()
        self.odometry.update(pose)
        arm_moving = bool(np.max(np.abs(self.arm_velocities())) > ARM_MOVING_SPEED)
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        reach_y = 0.0
        if arm_moving:  # the tool's lateral offset in the body frame
            tool = self.sim.client.getLinkState(
                self.body, self.links[TOOL_LINK], computeForwardKinematics=True
            )[4]
            reach_y = -s * (tool[0] - pose.x) + c * (tool[1] - pose.y)
        forward, left, turn = self.base_controller.update(  # Spot walks on its odometry
            self.odometry.planar(pose), dt, arm_moving=arm_moving, arm_reach_y=reach_y
        )
        client = self.sim.client
        if self.faults is not None:  # a stumble pushes the body to its left
            walking = math.hypot(forward, left) > WALKING_SPEED
            left += self.faults.push(self.sim.time, walking=walking)
        client.setJointMotorControlArray(
            self.body,
            self._base,
            pybullet.VELOCITY_CONTROL,
            targetVelocities=[c * forward - s * left, s * forward + c * left, turn],
            forces=[BASE_MOTOR_FORCE] * 3,
        )
        lim = self.base_controller.limits
        effort = max(math.hypot(forward / lim.forward, left / lim.sideways), abs(turn) / lim.turn)
        sway = self.gait.update(effort, dt).as_array()
        now = np.array([s[0] for s in client.getJointStates(self.body, self._sway)])
        client.setJointMotorControlArray(  # stiff: at the gait's sway after this step
            self.body,
            self._sway,
            pybullet.VELOCITY_CONTROL,
            targetVelocities=list((sway - now) / dt),
            forces=[BASE_MOTOR_FORCE] * 3,
        )

    def _control_arm(self) -> None:
        if self._arm_trajectory is None:
            target, velocity = self._arm_hold, self._arm_servo_velocity
        else:
            target, velocity = self._arm_trajectory.sample(
                self.sim.time - self._arm_trajectory_start
            )
            self._arm_hold = target
        limits = self.arm_limits
        for i, joint in enumerate(self._arm):
            self.sim.client.setJointMotorControl2(
                self.body,
                joint,
                pybullet.POSITION_CONTROL,
                targetPosition=float(target[i]),
                targetVelocity=float(velocity[i]),
                force=float(limits.effort[i]),
                maxVelocity=float(limits.velocity[i]),
                positionGain=0.2,
                velocityGain=1.0,
            )

    def _control_fingers(self) -> None:
        for joint in self._fingers:
            self.sim.client.setJointMotorControl2(
                self.body,
                joint,
                pybullet.POSITION_CONTROL,
                targetPosition=self._finger_target,
                force=self._grip_force,
                maxVelocity=FINGER_SPEED,
            )
