"""Running the robot through time: every physics step goes through here, so that the run's
poses and camera frames are logged at their rates, commands reach the robot after their latency
(tasks/compute.py), and tasks share one way to follow arm trajectories and to wait for a
computation."""

from __future__ import annotations

from collections import deque
from collections.abc import Callable

import numpy as np

from spotgrasp.config import ComputeConfig
from spotgrasp.faults import FaultPlan
from spotgrasp.planning.pace import ARRIVED_JOINTS, SETTLE_MAX
from spotgrasp.robot import ArmTrajectory, Robot
from spotgrasp.tasks.compute import ComputeClock, Link
from spotgrasp.tasks.run_log import RunLog

COLLISION_ERROR = 0.2  # rad of tracking error: something blocks the arm
FINGER_WINDOW = 0.05  # s between readings of the finger opening
FINGERS_STILL = 0.0005  # m the opening changes over a window once the fingers stop (10 mm/s)
# s a command to Spot waits for its acknowledgement before it is sent again (an estimate: ten
# of its latencies); commands after it wait behind it, as a client's one RPC at a time does
COMMAND_DEADLINE = 0.5


def let_pass(robot: Robot, seconds: float) -> None:
    """Let `seconds` (in whole control periods) pass under the last commands, unlogged and with
    nothing charged: a standing robot between the still frames of a command that is no
    strategy (localise, its gaze)."""
    for _ in range(round(seconds / robot.timestep)):
        robot.step()


class FingerWatch:
    """Whether the fingers have stopped moving, by the gripper's own position sensing: closing,
    they have met the object (or each other); opening, they are open. A real gripper reports
    the same ("object detected"); a fixed wait left every grasp idle for ~0.6 s."""

    def __init__(self, robot: Robot):
        self.robot = robot
        self.opening = robot.gripper_opening()
        self.read_at = robot.time

    def stopped(self) -> bool:
        if self.robot.time - self.read_at < FINGER_WINDOW:
            return False
        opening = self.robot.gripper_opening()
        still = abs(opening - self.opening) < FINGERS_STILL
        self.opening, self.read_at = opening, self.robot.time
        return still


class Executor:
    """Steps one robot, logging it and the objects; delivers commands after their latency (and
    the run's faults: a lost command, a latency spike); follows and waits for arm motions."""

    def __init__(
        self,
        robot: Robot,
        compute: ComputeConfig,
        run_log: RunLog,
        faults: FaultPlan | None = None,
    ):
        self.robot = robot
        self.run_log = run_log
        self.faults = faults
        spike = (lambda: faults.compute_factor(robot.time)) if faults else (lambda: 1.0)
        self.compute = ComputeClock(compute, spike=spike)
        self._in_flight: dict[Link, deque[tuple[float, Callable[[], None]]]] = {
            "spot": deque(),
            "arm": deque(),
        }

    def send(self, link: Link, command: Callable[[], None], *, after: float = 0.0) -> None:
        """Apply `command` to the robot once it arrives over `link`: `after` seconds of
        computing, then the link's latency. Commands on one link arrive in order; one the
        run's faults lose arrives when it is sent again, after COMMAND_DEADLINE."""
        arrives = self.robot.time + after + self.compute.command(link)
        if link == "spot" and self.faults and self.faults.command_lost(self.robot.time + after):
            arrives += COMMAND_DEADLINE + self.compute.command(link)
        queue = self._in_flight[link]
        if arrives <= self.robot.time and not queue:
            command()
        else:
            queue.append((max(arrives, queue[-1][0] if queue else arrives), command))

    def in_flight(self, link: Link) -> bool:
        """A command sent over `link` has not arrived yet."""
        return bool(self._in_flight[link])

    def command(self, link: Link, command: Callable[[], None]) -> None:
        """Send and wait until it arrives (a stop-and-go strategy: the robot meanwhile does
        what it was last told)."""
        self.send(link, command)
        while self.in_flight(link):
            self.step()

    def step(self) -> None:
        for queue in self._in_flight.values():
            while queue and queue[0][0] <= self.robot.time:
                queue.popleft()[1]()
        self.run_log.log_step()
        self.robot.step()

    def think(self, seconds: float) -> None:
        """A computation's result is usable `seconds` from now: physics runs on meanwhile."""
        self.wait(seconds)

    def wait(
        self,
        seconds: float,
        *,
        until: Callable[[], bool] | None = None,
    ) -> None:
        """Step for `seconds`, or until `until()` says so."""
        end = self.robot.time + seconds
        while self.robot.time < end and not (until is not None and until()):
            self.step()

    def track(
        self,
        trajectory: ArmTrajectory,
        *,
        check_collision: bool = True,
    ) -> bool:
        """Follow a trajectory, then let the arm arrive (planning/pace.py); False if it falls
        far behind (it is blocked)."""
        robot = self.robot
        self.command("arm", lambda: robot.command_arm(trajectory))
        started = self.robot.time
        while self.robot.time - started < trajectory.duration:
            self.step()
            wanted, _ = trajectory.sample(self.robot.time - started)
            if check_collision and np.max(np.abs(robot.arm_positions() - wanted)) > COLLISION_ERROR:
                return False
        self.arrive(trajectory.positions[-1])
        return True

    def arrive(self, q: np.ndarray) -> None:
        """Wait, at most SETTLE_MAX, for the arm to reach `q` after its move's end."""
        robot = self.robot
        self.wait(
            SETTLE_MAX,
            until=lambda: bool(np.max(np.abs(robot.arm_positions() - q)) < ARRIVED_JOINTS),
        )

    def move_arm_to(self, q: np.ndarray | tuple[float, ...]) -> None:
        """A smooth joint move (no planning: between known free poses), then arrive."""
        moves: list[ArmTrajectory] = []
        self.command("arm", lambda: moves.append(self.robot.move_arm_to(q)))
        self.wait(moves[0].duration)
        self.arrive(np.asarray(q, dtype=float))
