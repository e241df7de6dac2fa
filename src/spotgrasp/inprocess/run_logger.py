"""The run log of a run in this process (tasks/run_log.py's `RunLog`): the static scene once;
poses, plots and trails each LOG_EVERY steps; every camera at its rate; the phases, the failures
and the outcome as they happen. It reads the simulated world (its shapes, true poses, ground
truth for the plots): it records a run, and nothing it reads reaches the robot's decisions.

Each camera's stream holds one frame per exposure period of its rate (record/frames.py). Frames
that perception renders are logged with its detections; a period in which perception rendered
none gets one the logger renders itself at the period's last step (a strategy stops looking while
it grasps, exactly when a user wants to see the cameras), with a random stream of its own for the
depth noise: a recorded run sees, decides and moves exactly as an unrecorded one. Everything is
logged at the world's time at the moment it is logged (the recorder follows the world's clock).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from spotgrasp import __version__
from spotgrasp.perception.types import Detection
from spotgrasp.record import CameraStream, Layout, Recorder
from spotgrasp.sim.cameras import CAMERAS, CameraFrame, CameraName
from spotgrasp.sim.robot import BODY_LINK, TOOL_LINK
from spotgrasp.sim.visuals import visual_shapes
from spotgrasp.sim.world import World
from spotgrasp.tasks.run_log import log_frame

BASE_ENTITY = "base"  # DESIGN §3.4 names Spot's body `world/robot/base`
LOG_EVERY = 12  # physics steps between logged poses and plot samples (20 Hz at 240 Hz physics)
RECORDING_STREAM = 0x5EC0  # seeds the recording's own depth noise, beside the scene's seed
TRAIL_HEIGHT = 0.02  # m: the base trail is drawn just above the floor
# m above where it lay: the target is picked up, and the estimate of where it lay is no longer
# compared with it (its "error" would plot the lift)
LIFTED = 0.02
M_TO_MM = 1000.0


class RunLogger:
    """Binds a world to a recorder, so tasks log with one call per event."""

    def __init__(self, world: World, recorder: Recorder):
        self.world = world
        self.recorder = recorder
        recorder.follow_clock(lambda: (world.sim.steps, world.time))
        robot = world.robot
        shapes = visual_shapes(world.sim.client, robot.body)
        names = {index: name for name, index in robot.links.items()}
        self._links = {names[index]: self._entity(names[index]) for index in shapes}
        self._shapes = {self._entity(names[i]): s for i, s in shapes.items()}
        self._rng = np.random.default_rng([world.scene.seed, RECORDING_STREAM])
        self._cameras: tuple[CameraName, ...] = ()
        self._logged_step: int | None = None
        self._phases: dict[str, int] = {}
        self._phase: str | None = None
        self._trails: dict[str, list[np.ndarray]] = {"base": [], "tool": []}

    @staticmethod
    def _entity(link: str) -> str:
        return BASE_ENTITY if link == BODY_LINK else link

    def log_setup(self, *, cameras: Sequence[CameraName]) -> None:
        """Static context: run metadata, robot and object geometry, the blueprint."""
        world, recorder = self.world, self.recorder
        if not recorder.enabled:
            return
        scene = world.scene
        recorder.log_metadata(
            {
                "scene": scene.name,
                "seed": scene.seed,
                "target": scene.target,
                "objects": ", ".join(f"{o.name} ({o.object_class})" for o in scene.objects),
                "noise": f"tracking {scene.noise.base_tracking}, depth {scene.noise.depth}",
                "cameras (Hz)": ", ".join(f"{c} {getattr(scene.cameras, c):g}" for c in cameras),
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
        self._cameras = tuple(c for c in cameras if getattr(scene.cameras, c) > 0)
        sensor = scene.cameras.images == "sensor"  # the size World.capture renders at, unzoomed
        lenses = {c: CAMERAS[c].image_lens(sensor=sensor) for c in self._cameras}
        recorder.set_camera_streams(
            {
                c: CameraStream(getattr(scene.cameras, c), (lens.width, lens.height))
                for c, lens in lenses.items()
            }
        )
        base, target = world.robot.true_base_pose(), world.object_pose(scene.target).position
        recorder.send_blueprint(
            Layout(
                cameras=tuple(cameras),
                upright=tuple(c for c in cameras if CAMERAS[c].rolled),
                depth_ranges_m={c: CAMERAS[c].depth_range for c in cameras},
                robot_start_xy=(base.x, base.y),
                target_xy=(float(target[0]), float(target[1])),
            )
        )
        recorder.log_outcome({"state": "running"})

    def log_step(self) -> None:
        """Every LOG_EVERY steps the poses, plots, trails and estimates; at the last step of a
        camera's exposure period that has no frame yet, one rendered now. Call it once per
        physics step (or once per still frame)."""
        world, recorder = self.world, self.recorder
        if not recorder.enabled:
            return
        steps = world.sim.steps
        if self._logged_step is None or steps - self._logged_step >= LOG_EVERY:
            self._logged_step = steps
            recorder.log_link_poses(
                {entity: world.robot.link_pose(link) for link, entity in self._links.items()}
            )
            recorder.log_object_poses(world.object_poses())
            self._log_plots()
        for camera in self._cameras:
            stream = recorder.camera_stream(camera)
            closing = stream is not None and stream.closes(world.time, world.sim.timestep)
            if closing and recorder.wants_frame(camera, world.time):
                self.log_frame(world.capture(camera, rng=self._rng), detections=())

    def log_frame(self, frame: CameraFrame, detections: Sequence[Detection] | None = None) -> None:
        log_frame(self.recorder, frame, detections)

    def log_phase(self, name: str) -> None:
        """The strategy entered a phase: an event, and the phase plot's line from now on."""
        self._phase = name
        self._phases.setdefault(name, len(self._phases) + 1)
        self.recorder.log_event(f"phase: {name}")
        since = f"{self.world.time:.2f}"
        self.recorder.log_outcome({"state": "running", "phase": name, "since_s": since})

    def log_failure(self, reason: str, *, final: bool = True) -> None:
        """Why the run (or, not final, one attempt that will be retried) failed, when it did."""
        what = "failure" if final else "attempt failed"
        self.recorder.log_event(f"{what}: {reason}", "error" if final else "warn")

    def log_outcome(self, result: Mapping[str, object]) -> None:
        """The run's result, as the command reports it."""
        recorder = self.recorder
        if not recorder.enabled:
            return
        self._log_plots()
        recorder.log_outcome(result)
        recorder.log_event(f"outcome: {_summary(result)}")

    def _log_plots(self) -> None:
        """One sample of every plot line (layout.PLOTS), and the trails."""
        world, recorder, robot = self.world, self.recorder, self.world.robot
        target = world.object_pose(world.scene.target).position
        base, tool = robot.true_base_pose(), robot.link_pose(TOOL_LINK).position
        base_xy = np.array([base.x, base.y])
        recorder.log_scalar("distance", "base_to_target", np.linalg.norm(target[:2] - base_xy))
        recorder.log_scalar("distance", "tool_to_target", np.linalg.norm(target - tool))
        estimate = recorder.last_estimate(world.scene.target)
        lift = world.target_lift()
        if estimate is not None:
            position, covariance = estimate
            if lift < LIFTED:
                recorder.log_scalar("estimate", "error", np.linalg.norm(position - target))
            if covariance is not None:
                sigma = np.sqrt(max(float(np.max(np.linalg.eigvalsh(covariance))), 0.0))
                recorder.log_scalar("estimate", "two_sigma", 2.0 * sigma)
        recorder.log_scalar("base", "speed", np.linalg.norm(robot.base_velocity_odom()[:2]))
        controller = robot.base_controller
        if controller.goal is not None:
            goal = np.array([controller.goal.x, controller.goal.y])
            recorder.log_scalar("base", "to_goal", np.linalg.norm(goal - base_xy))
            if controller.target is not None:
                heading = np.array([controller.target.x, controller.target.y])
                recorder.log_scalar("base", "tracking_error", np.linalg.norm(heading - goal))
        recorder.log_scalar("gripper", "opening_mm", robot.gripper_opening() * M_TO_MM)
        recorder.log_scalar("gripper", "force_N", robot.gripper_force())
        recorder.log_scalar("lift", "height", lift)
        if self._phase is not None:
            recorder.log_scalar("phase", self._phase, self._phases[self._phase])
        recorder.refresh_estimates()
        self._trails["base"].append(np.array([base.x, base.y, TRAIL_HEIGHT]))
        self._trails["tool"].append(tool)
        for what, points in self._trails.items():
            recorder.log_trail(what, np.array(points))


def _summary(result: Mapping[str, object]) -> str:
    if "success" not in result:
        return ", ".join(f"{k} {v}" for k, v in result.items() if not isinstance(v, list | dict))
    if result["success"]:
        closing = result.get("base_speed_at_close_mps")
        moving = "" if closing is None else f", Spot at {closing} m/s as the fingers closed"
        return f"success, grasp time {result.get('grasp_time_s')} s{moving}"
    return f"failed: {result.get('failure')}"
