"""What every run logs to the recorder: the static scene once, poses each step, camera frames."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from spotgrasp import __version__
from spotgrasp.perception.types import Detection
from spotgrasp.record import Recorder
from spotgrasp.sim.cameras import CameraFrame
from spotgrasp.sim.robot import BODY_LINK
from spotgrasp.sim.visuals import visual_shapes
from spotgrasp.sim.world import World

BASE_ENTITY = "base"  # DESIGN §3.4 names Spot's body `world/robot/base`


class RunLogger:
    """Binds a world to a recorder, so tasks log with one call per event."""

    def __init__(self, world: World, recorder: Recorder):
        self.world = world
        self.recorder = recorder
        robot = world.robot
        shapes = visual_shapes(world.sim.client, robot.body)
        names = {index: name for name, index in robot.links.items()}
        self._links = {names[index]: self._entity(names[index]) for index in shapes}
        self._shapes = {self._entity(names[i]): s for i, s in shapes.items()}

    @staticmethod
    def _entity(link: str) -> str:
        return BASE_ENTITY if link == BODY_LINK else link

    def log_setup(self, *, cameras: Sequence[str]) -> None:
        """Static context: run metadata, robot and object geometry, the blueprint."""
        world, recorder = self.world, self.recorder
        recorder.log_metadata(
            {
                "scene": world.scene.name,
                "seed": world.scene.seed,
                "renderer": world.sim.renderer,
                "timestep_s": world.sim.timestep,
                "compute_profile": world.scene.compute.profile,
                "compute_scale": world.scene.compute.scale,
                "spotgrasp": __version__,
            }
        )
        for entity, shapes in self._shapes.items():
            recorder.log_link_geometry(entity, shapes)
        for name, body in world.objects.items():
            for shapes in visual_shapes(world.sim.client, body).values():
                recorder.log_object_geometry(name, shapes)
        recorder.send_blueprint(cameras)

    def log_step(self) -> None:
        """Timelines, robot link poses and true object poses at the current step."""
        world, recorder = self.world, self.recorder
        if not recorder.enabled:
            return
        recorder.set_time(step=world.sim.steps, sim_time=world.time)
        recorder.log_link_poses(
            {entity: world.robot.link_pose(link) for link, entity in self._links.items()}
        )
        recorder.log_object_poses(world.object_poses())

    def log_frame(self, frame: CameraFrame, detections: Sequence[Detection] | None = None) -> None:
        log_frame(self.recorder, frame, detections)


def log_frame(
    recorder: Recorder, frame: CameraFrame, detections: Sequence[Detection] | None = None
) -> None:
    """A camera frame, and the boxes found in it when a detector ran."""
    recorder.log_camera(
        frame.camera,
        intrinsics=frame.image_intrinsics,
        pose=frame.image_pose,
        image=frame.image,
        depth_mm=frame.depth_mm,
        depth_intrinsics=frame.depth_intrinsics,
        depth_pose=frame.depth_pose,
    )
    if detections is not None:
        recorder.log_detections(
            frame.camera,
            boxes_xyxy=np.array([d.box_xyxy for d in detections]).reshape(-1, 4),
            labels=[d.label for d in detections],
            scores=[d.score for d in detections],
        )
