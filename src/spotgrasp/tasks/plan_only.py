"""`spotgrasp plan`: perceive, choose the grasp and plan the arm (and the base goal when the
object is out of reach) without executing anything.

Description: one perception call, then the grasp planner from where Spot stands; if the object is
unreachable from there, the base goal of the proximity rule (planning/base.py) and the arm plan
as it would be from that goal.
Success conditions: an arm plan exists (from here or from the base goal).
"""

from __future__ import annotations

import numpy as np

from spotgrasp.config import SceneConfig
from spotgrasp.planning import ik
from spotgrasp.planning.base import base_goal
from spotgrasp.planning.grasp_plan import GraspPlanner, PlanFailure
from spotgrasp.record import Recorder
from spotgrasp.robot import Robot, load_arm_chain
from spotgrasp.tasks.run_log import RunLog
from spotgrasp.tasks.static_grasp import Perceiver


def plan_from_here(
    robot: Robot,
    *,
    scene: SceneConfig,
    perceiver: Perceiver,
    run_log: RunLog,
    recorder: Recorder,
    generator: str = "pose_aware",
) -> dict:
    """The plan as JSON (DESIGN §3.3), plus the failure reason and candidate count."""
    run_log.log_setup(cameras=("wrist", "spot_left", "spot_right"))
    run_log.log_step()
    base = robot.base_pose()
    estimate = perceiver(robot, scene.target_object.object_class)
    out = {
        "success": False,
        "planning_time_s": 0.0,
        "base_goal": {"x": base.x, "y": base.y, "yaw": base.yaw},
        "grasp_pose": None,
        "arm_path_joints": 0,
        "failure": None,
        "candidates": 0,
        "recording": str(recorder.path) if recorder.path else None,
    }
    if isinstance(estimate, str):
        return {**out, "failure": estimate}
    recorder.log_estimate(scene.target, position=estimate.position, covariance=estimate.covariance)
    planner = GraspPlanner(load_arm_chain(), ik.planning_limits(robot.arm_limits), seed=scene.seed)
    try:
        q_now = robot.arm_positions()
        plan = planner.plan(estimate, base=base, q_now=q_now, generator=generator)
        elapsed = plan.planning_time_s
        if isinstance(plan, PlanFailure) and plan.reason == "unreachable":
            base = base_goal(base, estimate.position[:2])
            plan = planner.plan(estimate, base=base, q_now=q_now, generator=generator)
            elapsed += plan.planning_time_s
    finally:
        planner.close()
    recorder.log_base_goal(base.to_pose())
    out.update(
        planning_time_s=elapsed,
        base_goal={"x": base.x, "y": base.y, "yaw": base.yaw},
        candidates=len(plan.candidates),
    )
    if isinstance(plan, PlanFailure):
        return {**out, "failure": plan.reason}
    recorder.log_grasp(plan.candidate.pose, pre_grasp=plan.candidate.pre_grasp)
    recorder.log_ee_path(plan.ee_path)
    pose = plan.candidate.pose
    return {
        **out,
        "success": True,
        "grasp_pose": {
            "position": np.round(pose.position, 4).tolist(),
            "quaternion_xyzw": np.round(pose.quaternion, 5).tolist(),
            "label": plan.candidate.label,
        },
        "arm_path_joints": plan.joint_waypoints,
    }
