"""Running the robot through time: every physics step goes through here, so that the run's
poses and camera frames are logged at their rates, and tasks share one way to follow arm
trajectories."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from spotgrasp.record import Recorder
from spotgrasp.sim.robot import ArmTrajectory
from spotgrasp.sim.world import World
from spotgrasp.tasks.outcome import LiftWatch
from spotgrasp.tasks.run_log import RunLogger

SETTLE = 0.3  # s after each arm move for the tracking to settle
COLLISION_ERROR = 0.2  # rad of tracking error: something blocks the arm
FINGER_WINDOW = 0.05  # s between readings of the finger opening
FINGERS_STILL = 0.0005  # m the opening changes over a window once the fingers stop (10 mm/s)


class FingerWatch:
    """Whether the fingers have stopped moving, by the gripper's own position sensing: closing,
    they have met the object (or each other); opening, they are open. A real gripper reports
    the same ("object detected"); a fixed wait left every grasp idle for ~0.6 s."""

    def __init__(self, world: World):
        self.world = world
        self.opening = world.robot.gripper_opening()
        self.read_at = world.time

    def stopped(self) -> bool:
        if self.world.time - self.read_at < FINGER_WINDOW:
            return False
        opening = self.world.robot.gripper_opening()
        still = abs(opening - self.opening) < FINGERS_STILL
        self.opening, self.read_at = opening, self.world.time
        return still


class Executor:
    """Steps one world, logging the robot and objects; follows and waits for arm motions."""

    def __init__(self, world: World, recorder: Recorder):
        self.world = world
        self.recorder = recorder
        self.run_log = RunLogger(world, recorder)

    def step(self, watch: LiftWatch | None = None) -> None:
        self.run_log.log_step()
        self.world.step()
        if watch is not None:
            watch.update()

    def wait(
        self,
        seconds: float,
        watch: LiftWatch | None = None,
        *,
        until: Callable[[], bool] | None = None,
    ) -> None:
        """Step for `seconds`, or until `until()` says so."""
        end = self.world.time + seconds
        while self.world.time < end and not (until is not None and until()):
            self.step(watch)

    def track(
        self,
        trajectory: ArmTrajectory,
        *,
        watch: LiftWatch | None = None,
        check_collision: bool = True,
        settle: float = SETTLE,
    ) -> bool:
        """Follow a trajectory; False if the arm falls far behind (it is blocked)."""
        robot = self.world.robot
        robot.command_arm(trajectory)
        started = self.world.time
        while self.world.time - started < trajectory.duration:
            self.step(watch)
            wanted, _ = trajectory.sample(self.world.time - started)
            if check_collision and np.max(np.abs(robot.arm_positions() - wanted)) > COLLISION_ERROR:
                return False
        self.wait(settle, watch)
        return True

    def move_arm_to(self, q: np.ndarray | tuple[float, ...]) -> None:
        """A smooth joint move (no planning: between known free poses), then settle."""
        trajectory = self.world.robot.move_arm_to(q)
        self.wait(trajectory.duration + SETTLE)
