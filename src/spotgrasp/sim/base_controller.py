"""Spot as a black box: SE(2) trajectory goals and body-frame velocity commands, velocity and
slew limits, and the way the real robot missed where it was sent (docs/robot.md). Pure numpy.

One error model covers every way of moving Spot. A *walk* runs from standing still to standing
still and draws one standard-normal triple when it starts. Spot's intention is a *reference*:
the body a perfect Spot would have under the commands (a goal approached, a velocity held, a
stop), within the limits. The real body is pulled onto the reference displaced by the walk's
error, in proportion to the share of the walk's planned length that the reference has covered
(and the reference slows where the displaced motion would break the limits: an overshooting
walk takes longer, it does not walk faster); so every walk ends displaced from where a perfect
Spot would have stood by the same error, however it was commanded:

- the error is mean + spread * draw from Table 5.4, in the frame of the walk (longitudinal along
  start -> end, lateral to its left), blended from the "without arm motion" row to the "with
  arm motion" row by the fraction of the walk during which the arm moved, its lateral bias
  pointing to the side the arm reaches to, in proportion to how far aside (up to SIDE_REACH);
- it is scaled by min(1, length / FULL_ERROR_DISTANCE) and by `scale` (a sensitivity knob);
- a new command mid-walk (a stop, a new goal) changes the walk's planned end, never its draw:
  what the walk had not yet shown of its error comes out as Spot comes to stand. That is the
  stop error. It is not drawn separately because Table 5.4's walks ended in stops too: an
  extra stop error would count the stop twice, and a walk ended by a stop would miss by more
  than one ordered as a goal.

Once Spot is near where it is headed, the arm moving no longer changes the error (it does not
make Spot creep on). Odometry stays true: Spot knows where it ended up. Its own obstacle
avoidance turns the body round the objects it has been told its cameras perceive
(sim/avoidance.py), whatever the command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Literal

import numpy as np

from spotgrasp.geometry import SE2, wrap_angle
from spotgrasp.sim.avoidance import Keepout, steer

TrackingNoise = Literal["none", "seed"]


class BaseStatus(str, Enum):
    """Spot's trajectory-command feedback (docs/robot.md)."""

    IDLE = "idle"
    GOING = "going_to_goal"
    NEAR = "near_goal"
    AT = "at_goal"


@dataclass(frozen=True)
class BaseLimits:
    """Velocity and slew limits in Spot's body frame (docs/robot.md, typical practice)."""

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


# Table 5.4 (docs/robot.md); heading correct to +-0.05 rad, read as 2 sigma.
STILL_ARM = ErrorRow(-0.035, 0.103, 0.083, 0.256, 0.025)
MOVING_ARM = ErrorRow(-0.189, 0.264, 0.195, 0.227, 0.025)
# Estimate (no source, swept): the report's trials walked a few metres; a walk shorter than
# this misses in proportion to its length.
FULL_ERROR_DISTANCE = 1.5
# Estimate (no source, swept): the tool this far (m) to one side of the body, on average while
# the arm moved, drifts Spot by Table 5.4's full lateral bias; nearer the centre line, less.
SIDE_REACH = 0.1
NEAR_DISTANCE, NEAR_HEADING = 0.15, 0.15
AT_DISTANCE, AT_HEADING, AT_SPEED = 0.01, 0.01, 0.02
POSITION_GAIN, HEADING_GAIN = 2.0, 2.0  # 1/s: proportional approach, capped by the limits
PLAN_STEP = 0.02  # s: the step of the look-ahead that finds where a velocity command ends


@dataclass
class Walk:
    """One walk from standing still: where it started, its error draw, and its reference."""

    start: SE2
    draw: np.ndarray  # standard normals: lateral, longitudinal, heading
    reference: SE2  # where a perfect Spot would be now
    end: SE2  # where the reference comes to stand under the current command
    planned: float = 0.0  # m the reference will have walked at `end`
    covered: float = 0.0  # m the reference has walked
    error: np.ndarray = field(default_factory=lambda: np.zeros(3))  # odom x, y, yaw at the end
    steps: int = 0
    arm_steps: int = 0
    reach_sum: float = 0.0  # tool's body-frame y summed over the steps the arm moved
    arrived: bool = False  # came near its displaced end: the error is settled

    @property
    def reach_side(self) -> float:
        """From -1 (the arm reached right on the whole, as in the report) to +1 (left): the
        tool's mean lateral offset while it moved, as a share of SIDE_REACH. The drift grows
        with it: an arm reaching straight ahead pulls Spot to neither side, and one whose
        reach crosses the centre line does not throw Spot's goal 0.4 m from side to side."""
        if self.arm_steps == 0:
            return 0.0
        return float(np.clip(self.reach_sum / self.arm_steps / SIDE_REACH, -1.0, 1.0))

    @property
    def shown(self) -> float:
        """The share of the walk's error that the body shows now: the share walked."""
        return min(self.covered / self.planned, 1.0) if self.planned > 1e-9 else 1.0


class BaseController:
    """Turns goals and velocity commands into body-frame velocities within Spot's limits."""

    def __init__(
        self,
        limits: BaseLimits,
        noise: TrackingNoise,
        rng: np.random.Generator,
        *,
        scale: float = 1.0,
    ):
        self.limits = limits
        self.noise = noise
        self.scale = scale  # on Table 5.4's means and spreads
        self._rng = rng
        self.goal: SE2 | None = None
        self.walk: Walk | None = None
        self.velocity = np.zeros(3)  # the body's, in its frame: forward, left, yaw rate
        self._reference_velocity = np.zeros(3)
        self._velocity_command: tuple[np.ndarray, float] | None = None
        self.keepouts: tuple[Keepout, ...] = ()  # perceived objects its avoidance walks round

    # --- commands -------------------------------------------------------------------------
    def command_goal(self, goal: SE2, pose: SE2) -> None:
        """A trajectory goal in the odom frame. The status reports it at once."""
        self._begin(pose)
        self.goal, self._velocity_command = goal, None
        self._replan()

    def command_velocity(
        self, velocity: tuple[float, float, float], duration: float, pose: SE2
    ) -> None:
        """A body-frame velocity (forward, left, yaw rate) held for `duration` seconds, then a
        stop; the same walk goes on if Spot is moving."""
        self._begin(pose)
        self.goal = None
        self._velocity_command = (np.asarray(velocity, dtype=float), duration)
        self._replan()

    def stop(self, pose: SE2) -> None:
        self.command_velocity((0.0, 0.0, 0.0), math.inf, pose)

    # --- feedback -------------------------------------------------------------------------
    @property
    def target(self) -> SE2 | None:
        """Where Spot will actually stand: the walk's planned end displaced by its error."""
        walk = self.walk
        if walk is None:
            return None
        end, error = walk.end, walk.error
        return SE2(end.x + error[0], end.y + error[1], wrap_angle(end.yaw + error[2]))

    def status(self, pose: SE2) -> BaseStatus:
        """Trajectory feedback: idle unless a goal was the last command."""
        target = self.target
        if self.goal is None or target is None:
            return BaseStatus.IDLE
        offset = pose.relative_to(target)
        distance, heading = math.hypot(offset.x, offset.y), abs(offset.yaw)
        if distance < AT_DISTANCE and heading < AT_HEADING and self._standing_still():
            return BaseStatus.AT
        if distance < NEAR_DISTANCE and heading < NEAR_HEADING:
            return BaseStatus.NEAR
        return BaseStatus.GOING

    # --- one step -------------------------------------------------------------------------
    def update(self, pose: SE2, dt: float, *, arm_moving: bool, arm_reach_y: float) -> np.ndarray:
        """Advance one step; returns the body-frame velocity to apply."""
        walk = self.walk
        if walk is None:
            self.velocity = self._slew(np.zeros(3), self.velocity, dt)
            return self.velocity
        # Spot's intention runs at a pace that keeps the displaced motion within the limits:
        # a walk that overshoots takes longer at full speed, rather than walking faster
        pace = 1.0 / max(self._ratio(self._displaced_velocity(pose)), 1.0)
        displaced = self._displaced_reference()  # now, where the body is now
        step = pace * dt
        wanted = self._reference_wanted(walk.reference, step)
        self._reference_velocity = self._slew(self._clip(wanted), self._reference_velocity, step)
        walk.reference = _integrate(walk.reference, self._reference_velocity, step)
        walk.covered += math.hypot(*self._reference_velocity[:2]) * step
        if self._velocity_command is not None and math.isinf(self._velocity_command[1]):
            self._replan()  # held until further notice: it may stop at any moment
        if not walk.arrived:  # the error builds up on the way, not once there
            self._track_arm(arm_moving, arm_reach_y)
            self._update_error()
            walk.arrived = self._reference_done() or (
                self.goal is not None and self.status(pose) is not BaseStatus.GOING
            )
        # Spot walks as it means to, off by its error (drifting aside, going on or stopping
        # short), and is pulled onto the displaced reference where a new plan moved it
        intended = pace * self._displaced_velocity(pose)
        pull = self._clip(self._approach(pose, displaced))
        wanted = self._clip(steer(pose, intended + pull, self.keepouts))
        self.velocity = self._slew(wanted, self.velocity, dt)
        return self.velocity

    def _displaced_velocity(self, pose: SE2) -> np.ndarray:
        """The displaced reference's velocity in the body frame: the reference's own, plus the
        walk's error spread over its planned length."""
        walk, ref_v = self.walk, self._reference_velocity
        c, s = math.cos(walk.reference.yaw), math.sin(walk.reference.yaw)
        odom = np.array([c * ref_v[0] - s * ref_v[1], s * ref_v[0] + c * ref_v[1], ref_v[2]])
        if not self._reference_done():
            odom += walk.error * math.hypot(ref_v[0], ref_v[1]) / max(walk.planned, 1e-9)
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        return np.array([c * odom[0] + s * odom[1], -s * odom[0] + c * odom[1], odom[2]])

    # --- the walk -------------------------------------------------------------------------
    def _begin(self, pose: SE2) -> None:
        """A command to a standing Spot starts a new walk, with a new draw."""
        if self.walk is None or self._standing_still():
            self.walk = Walk(
                start=pose, draw=self._rng.standard_normal(3), reference=pose, end=pose
            )
            self._reference_velocity = np.zeros(3)
        self.walk.arrived = False

    def _replan(self) -> None:
        """Where the reference will stand under the current command, and how far it walks."""
        walk = self.walk
        if self.goal is not None:
            ahead = math.hypot(self.goal.x - walk.reference.x, self.goal.y - walk.reference.y)
            walk.end, walk.planned = self.goal, walk.covered + ahead
        else:
            wanted, duration = self._velocity_command
            hold = duration if math.isfinite(duration) else 0.0
            walk.end, ahead = self._coast(wanted, hold)
            walk.planned = walk.covered + ahead
        self._update_error()

    def _coast(self, wanted: np.ndarray, hold: float) -> tuple[SE2, float]:
        """Look ahead: the reference holding `wanted` for `hold` seconds, then stopping."""
        pose, velocity = self.walk.reference, self._reference_velocity.copy()
        path, t = 0.0, 0.0
        while True:
            command = self._clip(wanted) if t < hold else np.zeros(3)
            velocity = self._slew(command, velocity, PLAN_STEP)
            if t >= hold and _still(velocity):
                return pose, path
            pose = _integrate(pose, velocity, PLAN_STEP)
            path += math.hypot(*velocity[:2]) * PLAN_STEP
            t += PLAN_STEP

    def _reference_wanted(self, reference: SE2, dt: float) -> np.ndarray:
        if self.goal is not None:
            return self._approach(reference, self.goal)
        if self._velocity_command is None:
            return np.zeros(3)
        wanted, remaining = self._velocity_command
        self._velocity_command = (wanted, remaining - dt)
        return wanted if remaining > 0.0 else np.zeros(3)

    def _reference_done(self) -> bool:
        """The reference stands at the end of a velocity command (a goal is approached
        asymptotically, so its walk ends when the body arrives)."""
        command = self._velocity_command
        spent = command is not None and (command[1] <= 0.0 or not np.any(command[0]))
        return spent and _still(self._reference_velocity)

    def _displaced_reference(self) -> SE2:
        walk = self.walk
        share = 1.0 if self._reference_done() else walk.shown
        ref, error = walk.reference, share * walk.error
        return SE2(ref.x + error[0], ref.y + error[1], wrap_angle(ref.yaw + error[2]))

    def _track_arm(self, arm_moving: bool, arm_reach_y: float) -> None:
        walk = self.walk
        walk.steps += 1
        if arm_moving:
            walk.arm_steps += 1
            walk.reach_sum += arm_reach_y

    def _update_error(self) -> None:
        """The walk's error at its end, in the odom frame, for its draw, arm and length."""
        walk = self.walk
        if self.noise == "none":
            walk.error = np.zeros(3)
            return
        arm_fraction = walk.arm_steps / max(walk.steps, 1)
        error = self.scale * _blend(STILL_ARM, MOVING_ARM, arm_fraction, walk.reach_side, walk.draw)
        start, end = walk.start, walk.end
        length = math.hypot(end.x - start.x, end.y - start.y)
        error *= min(1.0, length / FULL_ERROR_DISTANCE)
        direction = math.atan2(end.y - start.y, end.x - start.x) if length > 1e-6 else end.yaw
        c, s = math.cos(direction), math.sin(direction)
        lateral, longitudinal, heading = error
        along, aside = c * longitudinal - s * lateral, s * longitudinal + c * lateral
        walk.error = np.array([along, aside, heading])

    # --- motion within the limits ---------------------------------------------------------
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

    def _ratio(self, velocity: np.ndarray) -> float:
        """How far a body-frame velocity is out of the limits (1 on them)."""
        lim = self.limits
        linear = math.hypot(velocity[0] / lim.forward, velocity[1] / lim.sideways)
        return max(linear, abs(velocity[2]) / lim.turn)

    def _clip(self, velocity: np.ndarray) -> np.ndarray:
        """Scale the linear part into the forward/sideways ellipse; clip the turn rate."""
        lim = self.limits
        forward, left, turn = (float(v) for v in velocity)
        ratio = max(math.hypot(forward / lim.forward, left / lim.sideways), 1.0)
        return np.array([forward / ratio, left / ratio, min(max(turn, -lim.turn), lim.turn)])

    def _slew(self, wanted: np.ndarray, current: np.ndarray, dt: float) -> np.ndarray:
        """Towards `wanted` within the acceleration limits (scalar maths: it runs every step)."""
        linear_step, turn_step = self.limits.linear_accel * dt, self.limits.angular_accel * dt
        dx, dy = float(wanted[0] - current[0]), float(wanted[1] - current[1])
        shrink = min(1.0, linear_step / max(math.hypot(dx, dy), 1e-12))
        turn = min(max(float(wanted[2] - current[2]), -turn_step), turn_step)
        return np.array([current[0] + dx * shrink, current[1] + dy * shrink, current[2] + turn])

    def _standing_still(self) -> bool:
        return _still(self.velocity) and _still(self._reference_velocity)


def _still(velocity: np.ndarray) -> bool:
    return bool(math.hypot(velocity[0], velocity[1]) < AT_SPEED and abs(velocity[2]) < AT_SPEED)


def _integrate(pose: SE2, velocity: np.ndarray, dt: float) -> SE2:
    """One explicit Euler step of a body-frame velocity, as the simulator takes it."""
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    return SE2(
        pose.x + (c * velocity[0] - s * velocity[1]) * dt,
        pose.y + (s * velocity[0] + c * velocity[1]) * dt,
        wrap_angle(pose.yaw + velocity[2] * dt),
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
