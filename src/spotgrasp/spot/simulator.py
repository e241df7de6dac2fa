"""The simulator's own service, served beside Spot's: the arm half of the robot (joints,
trajectories, servo ticks, gripper, wrist frames), the clock (a step call, as a simulator's step
service: the client decides when physics runs, so a run replays and compute is charged on the
simulated clock exactly as in-process) and the judge's ground truth for scoring.

A real deployment replaces it: the arm by Kinova's Kortex driver, the clock by the wall clock,
the judge by a person. Messages are JSON (floats survive exactly: Python writes the shortest
repr that reads back the same), the wrist frame as Spot's own `GetImageResponse` proto.
"""

from __future__ import annotations

import dataclasses
import json
import re
import time
from collections.abc import Callable
from typing import Any

import grpc
import numpy as np
from bosdyn.api import image_pb2

from spotgrasp.geometry import Pose
from spotgrasp.robot import ArmTrajectory, CameraFrame, JointLimits, Keepout
from spotgrasp.sim.world import World
from spotgrasp.spot.convert import frame_of, frame_responses
from spotgrasp.verdict import Verdict

SERVICE = "spotgrasp.Simulator"


# The simulator service's JSON calls, each served by the servicer's method of the same name in
# snake case; the wrist image travels as Spot's own GetImageResponse.
JSON_METHODS = (
    "Describe",
    "Step",
    "CommandArm",
    "MoveArmTo",
    "ServoArm",
    "Gripper",
    "ObjectPose",
    "Verdict",
    "KeepClear",
)


def _snake_case(name: str) -> str:
    return re.sub(r"(?<!^)(?=[A-Z])", "_", name).lower()


def _json_in(data: bytes) -> Any:
    return json.loads(data.decode())


def _json_out(value: Any) -> bytes:
    return json.dumps(value).encode()


def _list(values: np.ndarray | tuple[float, ...]) -> list[float]:
    return [float(v) for v in np.asarray(values, dtype=float).ravel()]


class SimulatorService:
    """The server side, over the world (its calls run on the world's own thread)."""

    def __init__(
        self,
        world: World,
        now: Callable[[], float],
        after_step: Callable[[], None] = lambda: None,
    ):
        self.world, self.now, self.after_step = world, now, after_step

    def handler(self) -> grpc.GenericRpcHandler:
        json_methods = {name: getattr(self, _snake_case(name)) for name in JSON_METHODS}
        methods = {
            name: grpc.unary_unary_rpc_method_handler(
                self._call(method), request_deserializer=_json_in, response_serializer=_json_out
            )
            for name, method in json_methods.items()
        }
        methods["WristImage"] = grpc.unary_unary_rpc_method_handler(
            self._call(self.wrist_image),
            request_deserializer=_json_in,
            response_serializer=image_pb2.GetImageResponse.SerializeToString,
        )
        return grpc.method_handlers_generic_handler(SERVICE, methods)

    @staticmethod
    def _call(method: Callable[[Any], Any]) -> Callable[[Any, grpc.ServicerContext], Any]:
        def call(request: Any, context: grpc.ServicerContext) -> Any:
            return method(request)

        return call

    def _state(self) -> dict:
        robot = self.world.robot
        return {
            "time": self.world.time,
            "steps": self.world.sim.steps,
            "arm": _list(robot.arm_positions()),
            "arm_done": robot.arm_done(),
            "gripper_opening": robot.gripper_opening(),
        }

    def describe(self, request: dict) -> dict:
        limits = self.world.robot.arm_limits
        return {
            **self._state(),
            "scene": self.world.scene.name,
            "seed": self.world.scene.seed,
            "timestep": self.world.sim.timestep,
            "arm_limits": {
                "lower": _list(limits.lower),
                "upper": _list(limits.upper),
                "velocity": _list(limits.velocity),
                "effort": _list(limits.effort),
            },
        }

    def step(self, request: dict) -> dict:
        for _ in range(int(request.get("count", 1))):
            self.world.step()
            self.after_step()
        return self._state()

    def command_arm(self, request: dict) -> dict:
        trajectory = ArmTrajectory(np.array(request["times"]), np.array(request["positions"]))
        self.world.robot.command_arm(trajectory)
        return self._state()

    def move_arm_to(self, request: dict) -> dict:
        trajectory = self.world.robot.move_arm_to(np.array(request["goal"]))
        return {
            **self._state(),
            "times": _list(trajectory.times),
            "positions": trajectory.positions.tolist(),
        }

    def servo_arm(self, request: dict) -> dict:
        self.world.robot.servo_arm(np.array(request["position"]), np.array(request["velocity"]))
        return self._state()

    def gripper(self, request: dict) -> dict:
        if request["close"]:
            self.world.robot.close_gripper(float(request["force"]))
        else:
            self.world.robot.open_gripper()
        return self._state()

    def keep_clear(self, request: dict) -> dict:
        """The served Spot's obstacle avoidance told what the client's cameras perceive."""
        self.world.robot.keep_clear_of([Keepout(*k) for k in request["keepouts"]])
        return self._state()

    def object_pose(self, request: dict) -> dict:
        pose = self.world.object_pose(request["name"])
        return {"position": _list(pose.position), "quaternion": _list(pose.quaternion)}

    def verdict(self, request: dict) -> dict:
        return dataclasses.asdict(self.world.verdict())

    def wrist_image(self, request: dict) -> image_pb2.GetImageResponse:
        frame = self.world.capture("wrist", zoom=float(request.get("zoom", 1.0)))
        return image_pb2.GetImageResponse(image_responses=frame_responses(frame, self.now()))


class SimulatorLink:
    """The client side: the arm, the clock and the judge of a served simulation, each call a
    round trip with a deadline."""

    def __init__(self, channel: grpc.Channel, timeout: float, *, round_trips=None):
        self.timeout = timeout
        self.round_trips = round_trips  # a spot.backend.RoundTrips, to time every call
        self._calls = {
            name: channel.unary_unary(
                f"/{SERVICE}/{name}", request_serializer=_json_out, response_deserializer=_json_in
            )
            for name in JSON_METHODS
        }
        self._wrist = channel.unary_unary(
            f"/{SERVICE}/WristImage",
            request_serializer=_json_out,
            response_deserializer=image_pb2.GetImageResponse.FromString,
        )

    def _timed(self, name: str, call: Callable[[], Any]) -> Any:
        started = time.perf_counter()
        try:
            return call()
        finally:
            if self.round_trips is not None:
                self.round_trips.record(name, time.perf_counter() - started)

    def call(self, method: str, **request: Any) -> dict:
        return self._timed(method, lambda: self._calls[method](request, timeout=self.timeout))

    def wrist_frame(self, zoom: float, exposed_at: float) -> CameraFrame:
        response = self._timed(
            "WristImage", lambda: self._wrist({"zoom": zoom}, timeout=self.timeout)
        )
        return frame_of("wrist", list(response.image_responses), exposed_at)

    def object_pose(self, name: str) -> Pose:
        pose = self.call("ObjectPose", name=name)
        return Pose(pose["position"], pose["quaternion"])

    def verdict(self) -> Verdict:
        return Verdict(**self.call("Verdict"))


def joint_limits(described: dict) -> JointLimits:
    limits = described["arm_limits"]
    return JointLimits(*(np.array(limits[k]) for k in ("lower", "upper", "velocity", "effort")))
