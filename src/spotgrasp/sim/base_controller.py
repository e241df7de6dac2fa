"""Spot as a black box: SE(2) trajectory goals in the odom frame, velocity limits, slew limits,
and the way the real robot missed its goals (FACTS.md §2 and §5). Pure numpy, no pybullet.

The tracking-error model `seed` is calibrated on the report's Table 5.4: each walk (from standing
still to standing still) draws one standard-normal triple, and Spot walks to the commanded goal
displaced by mean + spread * draw, in the frame of the walk (longitudinal along start -> goal,
lateral to its left). The displacement blends from the "without arm motion" row to the "with arm
motion" row by the fraction of the walk during which the arm moved, and its lateral bias points to
the side the arm reaches to, in proportion to how far aside it reaches (up to SIDE_REACH). The
error builds up on the way: once Spot is near where it is headed, the arm moving does not make it
creep on. Odometry stays true: Spot knows where it ended up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import Literal

import numpy as np

from spotgrasp.geometry import SE2, wrap_angle

TrackingNoise = Literal["none", "seed"]


class BaseStatus(str, Enum):
    """Spot's trajectory-command feedback (FACTS §2)."""

    IDLE = "idle"
    GOING = "going_to_goal"
    NEAR = "near_goal"
    AT = "at_goal"


@dataclass(frozen=True)
class BaseLimits:
    """Velocity and slew limits in Spot's body frame (FACTS §2, typical practice)."""

    forward: float = 1.0
    sideways: float = 0.5
    turn: float = 1.2
    linear_accel: float = 4.0
    angular_accel: float = 2.0


@dataclass(frozen=True)
class ErrorRow:
    """One row of Table 5.4 in metres and radians: mean and sample spread."""

    lateral_mean: float
    lateral_std: float
    longitudinal_mean: float
    longitudinal_std: float
    heading_std: float


# Table 5.4 (FACTS §5); heading correct to +-0.05 rad, read as 2 sigma.
STILL_ARM = ErrorRow(-0.035, 0.103, 0.083, 0.256, 0.025)
MOVING_ARM = ErrorRow(-0.189, 0.264, 0.195, 0.227, 0.025)
# The report's trials walked a few metres; shorter walks miss proportionally less (estimate).
FULL_ERROR_DISTANCE = 1.5
NEAR_DISTANCE, NEAR_HEADING = 0.15, 0.15
AT_DISTANCE, AT_HEADING, AT_SPEED = 0.01, 0.01, 0.02
POSITION_GAIN, HEADING_GAIN = 2.0, 2.0  # 1/s: proportional approach, capped by the limits
SIDE_REACH = 0.1  # m: the tool this far to one side on average drifts Spot by the full bias


@dataclass
class Walk:
    """One walk from standing still: where it started and its error draw."""

    start: SE2
    draw: np.ndarray  # standard normals: lateral, longitudinal, heading
    steps: int = 0
    arm_steps: int = 0
    reach_sum: float = 0.0  # tool's body-frame y summed over the steps the arm moved
    arrived: bool = False  # came near its displaced goal: the error is settled

    @property
    def reach_side(self) -> float:
        """From -1 (the arm reached right on the whole, as in the report) to +1 (left): the
        tool's mean lateral offset while it moved, as a share of SIDE_REACH. The drift grows
        with it: an arm reaching straight ahead pulls Spot to neither side, and one whose
        reach crosses the centre line does not throw Spot's goal 0.4 m from side to side."""
        if self.arm_steps == 0:
            return 0.0
        return float(np.clip(self.reach_sum / self.arm_steps / SIDE_REACH, -1.0, 1.0))


class BaseController:
    """Turns SE(2) goals into body-frame velocities that respect Spot's limits."""

    def __init__(self, limits: BaseLimits, noise: TrackingNoise, rng: np.random.Generator):
        self.limits = limits
        self.noise = noise
        self._rng = rng
        self.goal: SE2 | None = None
        self.walk: Walk | None = None
        self.velocity = np.zeros(3)  # body frame: forward, left, yaw rate
        self._target: SE2 | None = None
        self._velocity_command: tuple[np.ndarray, float] | None = None

    def command_goal(self, goal: SE2, pose: SE2) -> None:
        """A trajectory goal in the odom frame; a new walk starts if Spot is standing still.
        The status reports the new goal at once, not from the next step."""
        if self.walk is None or self._standing_still():
            self.walk = Walk(start=pose, draw=self._rng.standard_normal(3))
        self.walk.arrived = False
        self.goal = goal
        self._target = self._displaced_goal(goal, self.walk)
        self._velocity_command = None

    def command_velocity(self, velocity: tuple[float, float, float], duration: float) -> None:
        """A body-frame velocity (forward, left, yaw rate) held for `duration` seconds."""
        self.goal, self.walk, self._target = None, None, None
        self._velocity_command = (np.asarray(velocity, dtype=float), duration)

    def stop(self) -> None:
        self.command_velocity((0.0, 0.0, 0.0), math.inf)

    @property
    def target(self) -> SE2 | None:
        """Where Spot is actually heading: the goal displaced by the tracking error."""
        return self._target

    def status(self, pose: SE2) -> BaseStatus:
        if self._target is None:
            return BaseStatus.IDLE
        offset = pose.relative_to(self._target)
        distance, heading = math.hypot(offset.x, offset.y), abs(offset.yaw)
        if distance < AT_DISTANCE and heading < AT_HEADING and self._standing_still():
            return BaseStatus.AT
        if distance < NEAR_DISTANCE and heading < NEAR_HEADING:
            return BaseStatus.NEAR
        return BaseStatus.GOING

    def update(self, pose: SE2, dt: float, *, arm_moving: bool, arm_reach_y: float) -> np.ndarray:
        """Advance one step; returns the body-frame velocity to apply."""
        if self._velocity_command is not None:
            wanted, remaining = self._velocity_command
            if remaining <= 0.0:
                wanted = np.zeros(3)
            self._velocity_command = (wanted, remaining - dt)
        elif self.goal is not None and self.walk is not None:
            if not self.walk.arrived:  # the error builds up on the way, not once there
                self._track_arm(arm_moving, arm_reach_y)
                self._target = self._displaced_goal(self.goal, self.walk)
                self.walk.arrived = self.status(pose) is not BaseStatus.GOING
            wanted = self._approach(pose, self._target)
        else:
            wanted = np.zeros(3)
        self.velocity = self._slew(self._clip(wanted), dt)
        return self.velocity

    def _track_arm(self, arm_moving: bool, arm_reach_y: float) -> None:
        walk = self.walk
        walk.steps += 1
        if arm_moving:
            walk.arm_steps += 1
            walk.reach_sum += arm_reach_y

    def _displaced_goal(self, goal: SE2, walk: Walk) -> SE2:
        if self.noise == "none":
            return goal
        arm_fraction = walk.arm_steps / max(walk.steps, 1)
        error = _blend(STILL_ARM, MOVING_ARM, arm_fraction, walk.reach_side, walk.draw)
        length = math.hypot(goal.x - walk.start.x, goal.y - walk.start.y)
        error *= min(1.0, length / FULL_ERROR_DISTANCE)
        direction = (
            math.atan2(goal.y - walk.start.y, goal.x - walk.start.x) if length > 1e-6 else goal.yaw
        )
        c, s = math.cos(direction), math.sin(direction)
        lateral, longitudinal, heading = error
        return SE2(
            goal.x + c * longitudinal - s * lateral,
            goal.y + s * longitudinal + c * lateral,
            wrap_angle(goal.yaw + heading),
        )

    def _approach(self, pose: SE2, target: SE2) -> np.ndarray:
        """Proportional approach, slowed so that it can stop within the slew limits."""
        local = target.relative_to(pose)
        distance = math.hypot(local.x, local.y)
        speed = min(
            POSITION_GAIN * distance, math.sqrt(2.0 * self.limits.linear_accel * 0.5 * distance)
        )
        linear = np.array([local.x, local.y]) / distance * speed if distance > 1e-9 else np.zeros(2)
        turn_brake = math.sqrt(2.0 * self.limits.angular_accel * 0.5 * abs(local.yaw))
        turn = math.copysign(min(HEADING_GAIN * abs(local.yaw), turn_brake), local.yaw)
        return np.array([linear[0], linear[1], turn])

    def _clip(self, velocity: np.ndarray) -> np.ndarray:
        """Scale the linear part into the forward/sideways ellipse; clip the turn rate."""
        lim = self.limits
        ratio = math.hypot(velocity[0] / lim.forward, velocity[1] / lim.sideways)
        linear = velocity[:2] / ratio if ratio > 1.0 else velocity[:2]
        return np.array([linear[0], linear[1], np.clip(velocity[2], -lim.turn, lim.turn)])

    def _slew(self, wanted: np.ndarray, dt: float) -> np.ndarray:
        step = (
            np.array(
                [self.limits.linear_accel, self.limits.linear_accel, self.limits.angular_accel]
            )
            * dt
        )
        linear_change = wanted[:2] - self.velocity[:2]
        norm = np.linalg.norm(linear_change)
        if norm > step[0]:
            linear_change *= step[0] / norm
        turn_change = np.clip(wanted[2] - self.velocity[2], -step[2], step[2])
        return np.array([*(self.velocity[:2] + linear_change), self.velocity[2] + turn_change])

    def _standing_still(self) -> bool:
        return bool(
            np.linalg.norm(self.velocity[:2]) < AT_SPEED and abs(self.velocity[2]) < AT_SPEED
        )


def _blend(
    still: ErrorRow, moving: ErrorRow, fraction: float, side: float, draw: np.ndarray
) -> np.ndarray:
    """Lateral, longitudinal, heading error of a walk with the arm moving `fraction` of it."""

    def row_error(row: ErrorRow, lateral_sign: float) -> np.ndarray:
        return np.array(
            [
                lateral_sign * row.lateral_mean + row.lateral_std * draw[0],
                row.longitudinal_mean + row.longitudinal_std * draw[1],
                row.heading_std * draw[2],
            ]
        )

    # The table's lateral bias is to the right, where the report's arm reached (-1 = right).
    return (1.0 - fraction) * row_error(still, 1.0) + fraction * row_error(moving, -side)
