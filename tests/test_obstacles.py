"""The world beyond the target: other perceived objects become tracks with an extent, things no
detector named are mapped from depth, the arm's planning scene avoids them (Spot's legs do not
check them), and the judge fails a run that pushed one more than 5 cm."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from spotgrasp.config import load_scene
from spotgrasp.geometry import SE2
from spotgrasp.perception.detection.oracle import box_from_mask
from spotgrasp.perception.localisation.depth_points import registered_depth
from spotgrasp.perception.localisation.localise import LocaliserConfig, Measurement
from spotgrasp.perception.maps.obstacles import ObstacleMap, floating
from spotgrasp.perception.maps.unknown import view_cells
from spotgrasp.perception.types import Detection
from spotgrasp.sim.planning_scene import PlanningScene
from spotgrasp.sim.robot import LOOK_POSE
from spotgrasp.sim.world import World
from spotgrasp.strategies.session import DynamicGraspResult
from spotgrasp.tasks.outcome import judged
from spotgrasp.verdict import DISTURBED

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def seen(label: str, position, *, sigma: float = 0.01, points=None) -> Measurement:
    position = np.asarray(position, dtype=float)
    return Measurement(
        camera="wrist",
        time=0.0,
        label=label,
        box_xyxy=np.zeros(4),
        position=position,
        covariance=np.eye(3) * sigma**2,
        systematic=np.eye(3) * 1e-6,
        method="depth",
        reason="depth",
        origin=np.zeros(3),
        range_m=2.0,
        height_m=2 * position[2],
        points_odom=np.zeros((0, 3)) if points is None else np.asarray(points, dtype=float),
    )


def test_other_objects_become_one_track_each_with_their_seen_extent():
    obstacles = ObstacleMap()
    face = [[2.0, y, z] for y in np.linspace(-0.08, 0.08, 9) for z in (0.02, 0.05, 0.09)]
    obstacles.update([seen("box", [2.04, 0.0, 0.045], points=face), seen("duck", [2.0, 0.5, 0.05])])
    obstacles.update([seen("box", [2.05, 0.01, 0.045], points=face)])  # the same box again
    found = {o.label: o for o in obstacles.obstacles()}
    assert sorted(found) == ["box", "duck"]
    box = found["box"]
    assert np.allclose(box.centre[:2], [2.045, 0.005], atol=0.01)
    # its face's points reach ~0.09 m from its centre: the box is at least that wide, not more
    # than that plus twice its centre's error
    assert 0.085 <= box.half_extents[0] <= 0.09 + 2 * 0.01 + 0.01
    assert box.half_extents[2] == np.float64(box.centre[2])
    # one labelled as something else where the target stands is the target, misdetected
    assert [o.label for o in obstacles.obstacles(target=np.array([2.0, 0.45, 0.1]))] == ["box"]


def test_a_duck_floating_at_the_height_of_the_gripper_is_not_mapped():
    """Every catalogue object stands on the floor: a box of another class whose depth points
    all stand 0.55-0.6 m up (the wrist detector read the gripper's fingers as a duck) is not an
    object; a box twice the catalogue's, its lowest points 7 cm up, is one."""
    fingers = [[2.0, y, z] for y in np.linspace(-0.05, 0.05, 6) for z in np.linspace(0.55, 0.6, 6)]
    box = [[2.0, y, z] for y in np.linspace(-0.15, 0.15, 6) for z in np.linspace(0.07, 0.18, 6)]
    assert floating(seen("duck", [2.05, 0.0, 0.3], points=fingers))
    assert not floating(seen("box", [2.1, 0.0, 0.09], points=box))
    assert not floating(seen("duck", [2.05, 0.0, 0.06]))  # no points: placed on the floor


def test_an_unnamed_box_is_mapped_from_depth_where_it_stands_and_a_named_one_is_not():
    """configs/box_on_the_way.yaml, realistic depth: the box 1.6 m ahead, twice the catalogue's
    size, seen by the wrist camera from the look pose. With no box detected it is an obstacle
    `unknown` standing where the box stands, as tall; with its box detected (here from the
    segmentation mask) no cell is occupied: nothing else on the floor stands out of its noise."""
    with World(load_scene(CONFIGS / "box_on_the_way.yaml")) as world:
        frame = world.capture("wrist", segmentation=True)
        box = world.object_pose("box1").position
        named = Detection(
            "box", 1.0, box_from_mask(frame.image_segmentation, world.objects["box1"])
        )
        body = world.robot.base_pose()
    registered, config = registered_depth(frame), LocaliserConfig()
    obstacles = ObstacleMap()
    obstacles.update([], view_cells(frame, registered, [], target=None, body=body, config=config))
    [found] = obstacles.obstacles()
    assert found.label == "unknown"
    assert np.hypot(*(found.centre - box)[:2]) < 0.05
    assert abs(2 * found.half_extents[2] - 2 * box[2]) < 0.03  # as tall as the box
    view = view_cells(frame, registered, [named], target=None, body=body, config=config)
    assert view.occupied == {} and len(view.free) > 100


def test_the_arm_plans_around_a_perceived_object_but_spots_legs_ignore_it():
    with PlanningScene() as scene:
        scene.set_base(SE2(0.0, 0.0, 0.0))
        free = scene.collision_fn()
        assert free(np.asarray(LOOK_POSE))
        scene.set_arm(LOOK_POSE)
        tool = scene.link_position("tool_frame")
        scene.set_obstacles([(tool, np.full(3, 0.02))])
        assert not free(np.asarray(LOOK_POSE)), "the wrist is inside the object's clearance"
        scene.set_obstacles([(tool + [0.0, 0.0, 0.06], np.full(3, 0.02))])
        assert not free(np.asarray(LOOK_POSE)), "within 3 cm of the object"
        scene.set_obstacles([(np.array([-0.2, 0.0, 0.42]), np.array([0.1, 0.1, 0.05]))])
        body = scene.links["body"]
        inside = scene.sim.client.getClosestPoints(scene.robot, scene.obstacles[0], 0.0, body)
        assert inside, "the object is in Spot's body"
        assert free(np.asarray(LOOK_POSE)), "where Spot stands is the base goal's concern"
        scene.set_obstacles([])
        assert free(np.asarray(LOOK_POSE))


def _result(success: bool) -> DynamicGraspResult:
    return DynamicGraspResult(
        success=success,
        strategy="continuous",
        failure=None if success else "grasp_missed",
        grasp_time_s=7.0 if success else None,
        phases={},
        base_goal=None,
        base_error_m=None,
        attempts=1,
        generator="pose_aware",
        compute_profile="onboard",
        compute_scale=1.0,
    )


def test_the_judge_fails_a_run_that_pushed_a_box(make_scene):
    scene = make_scene(
        [
            {"name": "bear", "class": "teddy_bear", "x": 3.0, "y": 0.0},
            {"name": "box1", "class": "box", "x": 3.0, "y": -0.4},
            {"name": "mug1", "class": "mug", "x": 2.0, "y": 1.0},
        ]
    )
    with World(scene) as world:
        assert world.verdict().disturbed() is None, "nothing moved yet"
        # a push: the box slides ~10 cm along the floor
        world.sim.client.resetBaseVelocity(world.objects["box1"], [0.0, -1.5, 0.0])
        world.run(1.0)
        pushed = judged(_result(True), world, world.step)
        missed = judged(_result(False), world, world.step)
    out = pushed.to_json()
    assert not pushed.success
    assert pushed.failure == "disturbed_box1"
    assert pushed.grasp_time_s is None
    assert out["moved_m"]["box1"] > DISTURBED
    assert out["judge"]["moved_m"] == out["moved_m"]
    assert out["moved_m"]["mug1"] < 0.005
    assert "bear" not in out["moved_m"]
    assert missed.failure == "grasp_missed", "a run that failed keeps its first reason"
