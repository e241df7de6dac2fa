"""A world built from a scene file: floor, light, objects, the robot and its cameras.

This is the only place that knows both the scene's ground truth and the robot: it hands out
camera frames and odometry to the layers above, and true object poses only for labelling and
scoring.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pybullet_data

from spotgrasp.config import ConfigError, SceneConfig
from spotgrasp.faults import FaultPlan
from spotgrasp.geometry import SE2, Pose
from spotgrasp.sim.cameras import (
    CAMERAS,
    CameraFrame,
    CameraName,
    DepthNoise,
    FrameLost,
    capture,
)
from spotgrasp.sim.carrier import Carrier
from spotgrasp.sim.client import Sim
from spotgrasp.sim.judge import WorldJudge
from spotgrasp.sim.objects import body_pose, spawn_object
from spotgrasp.sim.robot import ARM_POSES, FINGER_LINKS, HAND_LINKS, SimRobot
from spotgrasp.sim.textures import textured_urdf
from spotgrasp.verdict import Verdict

FLOOR_FRICTION = 0.9
FLOOR_URDF = "plane.urdf"  # of pybullet_data
SETTLE_TIME = 0.5  # s of physics before a run starts, so objects rest on the floor


class World:
    """The simulated scene: one `Sim` with the floor, objects and Spot + Kinova."""

    def __init__(self, scene: SceneConfig, *, settle: bool = True):
        self.scene = scene
        self.rng = np.random.default_rng(scene.seed)
        floor_image = _floor_image(scene.floor.texture)
        self.sim = Sim(timestep=scene.sim.timestep, renderer=scene.sim.renderer)
        client = self.sim.client
        self.floor = self._load_floor(floor_image, scene.floor.color)
        self.objects = {
            obj.name: spawn_object(
                client,
                obj.object_class,
                x=obj.x,
                y=obj.y,
                yaw=obj.yaw,
                scale=obj.scale,
                physics=scene.physics,
            )
            for obj in scene.objects
        }
        arm = ARM_POSES[scene.robot.arm] if isinstance(scene.robot.arm, str) else scene.robot.arm
        base = scene.robot.base
        self.faults = FaultPlan(scene.faults, scene.seed)  # the run's, from its start
        self.robot = SimRobot(
            self.sim,
            base=SE2(base.x, base.y, base.yaw),
            arm=arm,
            tracking_noise=scene.noise.base_tracking,
            rng=np.random.default_rng(self.rng.integers(2**63)),
            seed=scene.seed,
            tracking_scale=scene.noise.tracking_scale,
            sway=scene.noise.sway,
            odometry_drift=scene.noise.odometry_drift,
            faults=self.faults,
        )
        self.carriers: dict[str, Carrier] = {}  # the moving objects' drives, from the run's start
        self.robot.set_pad_friction(scene.physics.pad_friction)
        self._let_legs_through_floor()
        self._depth_noise = DepthNoise() if scene.noise.depth == "realistic" else None
        self._camera_rng = np.random.default_rng(self.rng.integers(2**63))
        if settle:
            for _ in range(round(SETTLE_TIME / self.sim.timestep)):
                self._physics_step()
        # the run starts here: the judge takes where everything rests, the faults and the
        # moving objects' paths count from now
        self.faults.begin(self.time)
        self.carriers = {
            obj.name: Carrier(client, self.objects[obj.name], obj.motion, self.time)
            for obj in scene.objects
            if obj.motion is not None
        }
        hand = frozenset(self.robot.links[name] for name in HAND_LINKS)
        fingers = frozenset(self.robot.links[name] for name in FINGER_LINKS)
        self._judge = WorldJudge(
            self.sim,
            self.objects,
            scene.target,
            (self.robot.body, hand),
            fingers=fingers,
            base_speed=self.robot.true_base_speed,
            carried={name: carrier.offset for name, carrier in self.carriers.items()},
        )

    @property
    def time(self) -> float:
        return self.sim.time

    def step(self) -> None:
        self._physics_step()
        self._judge.observe()

    def verdict(self) -> Verdict:
        """The world's judge on the run so far (sim/judge.py)."""
        return self._judge.verdict()

    def target_lift(self) -> float:
        """The target's lift now, as the judge measures it (for plots: scoring is `verdict`)."""
        return self._judge.lift_now

    def _physics_step(self) -> None:
        for carrier in self.carriers.values():
            carrier.update(self.sim.time)
        self.robot.control(self.sim.timestep)
        self.sim.step()

    def run(self, seconds: float) -> None:
        for _ in range(int(round(seconds / self.sim.timestep))):
            self.step()

    def capture(
        self,
        camera: CameraName,
        *,
        segmentation: bool = False,
        zoom: float = 1.0,
        rng: np.random.Generator | None = None,
    ) -> CameraFrame:
        """Render one camera now where it is, posed as the robot's kinematics and odometry have
        it (sim/odometry.py); its image
        at the size its detector reads (`zoom` times that for one that looks closer), or the
        sensor's if the scene says so. `rng`: the depth noise's random stream, by default the
        one perception's frames share; a frame rendered only to be recorded brings its own, so
        that recording changes nothing seen. A frame the run's faults lose raises FrameLost,
        one they darken comes without depth (a recording's own frames are never faulted)."""
        faulted = rng is None
        if faulted and self.faults.frame_lost(camera, self.time):
            raise FrameLost(camera)
        spec = CAMERAS[camera]
        sensor = self.scene.cameras.images == "sensor"
        frame = capture(
            self.sim,
            spec,
            image_pose=self.robot.link_pose(spec.image_link),
            depth_pose=self.robot.link_pose(spec.depth_link),
            light=self.scene.light,
            noise=self._depth_noise,
            rng=self._camera_rng if rng is None else rng,
            image_lens=spec.image_lens(zoom=zoom, sensor=sensor),
            segmentation=segmentation,
        )
        if faulted and self.faults.depth_lost(camera, self.time):
            frame = replace(frame, depth_mm=np.zeros_like(frame.depth_mm))
        return self.robot.odometry.frame(frame)

    def object_pose(self, name: str) -> Pose:
        """Ground truth, for labelling and scoring only."""
        return body_pose(self.sim.client, self.objects[name])

    def object_poses(self) -> dict[str, Pose]:
        return {name: self.object_pose(name) for name in self.objects}

    def close(self) -> None:
        self.sim.close()

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def paint_floor(self, texture: Path | None, rgb: tuple[float, float, float]) -> None:
        """Give the floor an image (None: plain) tinted `rgb`. The floor is loaded anew, since
        EGL does not draw a texture changed on a loaded body (sim/textures.py)."""
        self.sim.client.removeBody(self.floor)
        self.floor = self._load_floor(texture, rgb)
        self._let_legs_through_floor()

    def _load_floor(self, texture: Path | None, rgb: tuple[float, float, float]) -> int:
        client = self.sim.client
        floor = client.loadURDF(str(textured_urdf(FLOOR_URDF, texture)))
        client.changeDynamics(floor, -1, lateralFriction=FLOOR_FRICTION)
        client.changeVisualShape(floor, -1, rgbaColor=(*rgb, 1.0))
        return floor

    def _let_legs_through_floor(self) -> None:
        """Spot's legs are scenery: the black-box base glides, so its feet must not drag. The arm
        and gripper still collide with the floor."""
        for link in self.robot.base_links:
            self.sim.client.setCollisionFilterPair(self.robot.body, self.floor, link, -1, 0)


def _floor_image(texture: str | None) -> Path | None:
    """The scene's floor image file: a path, or a pybullet_data file name."""
    if texture is None:
        return None
    path = Path(texture)
    if not path.is_absolute() and not path.exists():
        path = Path(pybullet_data.getDataPath()) / texture
    if not path.is_file():
        raise ConfigError(f"floor.texture: no such image file '{texture}'")
    return path
