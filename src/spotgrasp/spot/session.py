"""A `Robot` over serve-spot: Spot's base and front cameras through bosdyn-client (SpotBase),
the arm, wrist camera and clock through the simulator's service (SimulatorLink), and the judge
beside them. Each control period: one step call, then at most one robot-state read and one
trajectory-feedback read (cached until the next step), as a real control loop samples once a
tick."""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from contextlib import contextmanager

import bosdyn.client
import grpc
import numpy as np

from spotgrasp.config import SceneConfig
from spotgrasp.geometry import SE2, Pose
from spotgrasp.robot import (
    ArmTrajectory,
    BaseStatus,
    CameraFrame,
    CameraName,
    JointLimits,
    Keepout,
    RobotLost,
)
from spotgrasp.spot.backend import RPC_TIMEOUT, RoundTrips, SpotAddress, SpotBase
from spotgrasp.spot.server import API_AUTHORITY, MAX_MESSAGE
from spotgrasp.spot.simulator import SimulatorLink, joint_limits
from spotgrasp.verdict import Verdict

USERNAME, PASSWORD = "BOSDYN_CLIENT_USERNAME", "BOSDYN_CLIENT_PASSWORD"  # the SDK's variables


class SpotUnavailable(ValueError):
    """No session with Spot: the credential variables are not set, or Spot cannot be reached or
    refuses them (the user's input to fix)."""


def credentials() -> tuple[str, str]:
    """The account, from the environment (never from a file)."""
    username, password = os.environ.get(USERNAME), os.environ.get(PASSWORD)
    if not username or not password:
        raise SpotUnavailable(f"set {USERNAME} and {PASSWORD} (Spot's account)")
    return username, password


class ServedRobot:
    """Implements `Robot`: Spot through bosdyn, the rest through the simulator's service."""

    def __init__(self, base: SpotBase, link: SimulatorLink):
        self.base, self.link = base, link
        described = self.guarded(link.call, "Describe")
        self.scene = (described["scene"], described["seed"])  # what serve-spot serves
        self.timestep = float(described["timestep"])
        self.arm_limits: JointLimits = joint_limits(described)
        self._state = described
        self._odometry: tuple[SE2, Pose, np.ndarray] | None = None
        self._last_odometry: tuple[SE2, Pose, np.ndarray] | None = None
        self._status: BaseStatus | None = None

    def guarded(self, method, *args, **kwargs):
        """A call to the simulator's service; a failed one is a lost robot."""
        try:
            return method(*args, **kwargs)
        except grpc.RpcError as error:
            self.base.lost = self.base.lost or f"spot_connection_lost: {error.code().name}"
            raise RobotLost(self.base.lost) from error

    def _sim(self, name: str, **request) -> dict:
        if self.base.lost is not None:
            raise RobotLost(self.base.lost)
        self._state = self.guarded(self.link.call, name, **request)
        return self._state

    # --- the clock ----------------------------------------------------------------------
    @property
    def time(self) -> float:
        return float(self._state["time"])

    @property
    def steps(self) -> int:
        return int(self._state["steps"])

    def step(self) -> None:
        self.base.check()
        self._sim("Step", count=1)
        self._odometry, self._status = None, None

    # --- Spot's base ----------------------------------------------------------------------
    def _odom(self) -> tuple[SE2, Pose, np.ndarray]:
        """This period's odometry; once Spot is lost, the last read (where the run's result
        says Spot was last seen)."""
        if self._odometry is None:
            if self.base.lost is not None and self._last_odometry is not None:
                return self._last_odometry
            self._odometry = self._last_odometry = self.base.odometry()
        return self._odometry

    def base_pose(self) -> SE2:
        return self._odom()[0]

    def body_pose(self) -> Pose:
        return self._odom()[1]

    def base_velocity_odom(self) -> np.ndarray:
        return self._odom()[2]

    def command_base_goal(self, goal: SE2) -> None:
        self.base.command_goal(goal)
        self._status = None

    def command_base_velocity(self, velocity: tuple[float, float, float], duration: float) -> None:
        self.base.command_velocity(velocity, duration)
        self._status = None

    def stop_base(self) -> None:
        self.base.stop()
        self._status = None

    def keep_clear_of(self, keepouts: Sequence[Keepout]) -> None:
        self._sim("KeepClear", keepouts=[[k.x, k.y, k.radius] for k in keepouts])

    def base_status(self) -> BaseStatus:
        if self._status is None:
            self._status = self.base.status()
        return self._status

    # --- cameras --------------------------------------------------------------------------
    def capture(
        self, camera: CameraName, *, segmentation: bool = False, zoom: float = 1.0
    ) -> CameraFrame:
        if segmentation:
            raise ValueError("a robot over its SDK has no ground-truth masks (oracle boxes)")
        if camera == "wrist":
            return self.guarded(self.link.wrist_frame, zoom, self.time)
        if zoom != 1.0:
            raise ValueError("Spot's cameras deliver their own size (zoom 1)")
        return self.base.capture(camera, self.time)

    # --- the arm and gripper --------------------------------------------------------------
    def arm_positions(self) -> np.ndarray:
        return np.array(self._state["arm"])

    def command_arm(self, trajectory: ArmTrajectory) -> None:
        self._sim(
            "CommandArm",
            times=trajectory.times.tolist(),
            positions=trajectory.positions.tolist(),
        )

    def move_arm_to(self, goal: tuple[float, ...] | np.ndarray) -> ArmTrajectory:
        moved = self._sim("MoveArmTo", goal=[float(v) for v in np.asarray(goal).ravel()])
        return ArmTrajectory(np.array(moved["times"]), np.array(moved["positions"]))

    def servo_arm(self, position: np.ndarray, velocity: np.ndarray) -> None:
        self._sim("ServoArm", position=position.tolist(), velocity=velocity.tolist())

    def arm_done(self) -> bool:
        return bool(self._state["arm_done"])

    def open_gripper(self) -> None:
        self._sim("Gripper", close=False)

    def close_gripper(self, force: float) -> None:
        self._sim("Gripper", close=True, force=float(force))

    def gripper_opening(self) -> float:
        return float(self._state["gripper_opening"])


class ServedJudge:
    """Ground truth from the served simulation, for scoring only."""

    def __init__(self, robot: ServedRobot):
        self.robot = robot

    def object_pose(self, name: str) -> Pose:
        return self.robot.guarded(self.robot.link.object_pose, name)

    def verdict(self) -> Verdict:
        return self.robot.guarded(self.robot.link.verdict)


@contextmanager
def served_robot(
    address: SpotAddress,
    scene: SceneConfig,
    *,
    account: tuple[str, str] | None = None,
    round_trips: RoundTrips | None = None,
) -> Iterator[tuple[ServedRobot, ServedJudge]]:
    """Connect to serve-spot at `address` as `account` (by default the SDK's variables'); the
    scene must be the one it serves. Spot is stopped and the lease returned on the way out.
    `round_trips` times every call."""
    username, password = account or credentials()
    try:
        base = SpotBase(address, username, password, round_trips=round_trips)
    except (bosdyn.client.Error, OSError) as error:
        where = f"{address.host}:{address.port}"
        raise SpotUnavailable(f"--spot: no session with Spot at {where}: {error}") from None
    channel = base.robot.ensure_secure_channel(
        API_AUTHORITY,
        options=[
            ("grpc.max_receive_message_length", MAX_MESSAGE),
            ("grpc.max_send_message_length", MAX_MESSAGE),
        ],
    )
    try:
        try:
            robot = ServedRobot(base, SimulatorLink(channel, RPC_TIMEOUT, round_trips=round_trips))
        except RobotLost as lost:
            raise SpotUnavailable(
                f"--spot: {address.host}:{address.port} serves no spotgrasp simulator (the arm "
                f"and the clock; a real Spot's arm driver is not part of spotgrasp): {lost}"
            ) from None
        if robot.scene != (scene.name, scene.seed):
            served, seed = robot.scene
            raise SpotUnavailable(
                f"--scene: serve-spot serves scene '{served}' (seed {seed}), "
                f"not '{scene.name}' (seed {scene.seed})"
            )
        yield robot, ServedJudge(robot)
    finally:
        if base.lost is None:
            base.stop_if_reachable()
        base.close()
