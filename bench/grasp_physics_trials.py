"""Grasp physics trials (issue 5, step a): results in bench/results/grasp_physics.md."""

import json
import sys
import time

import numpy as np

from spotgrasp.config import parse_scene
from spotgrasp.planning import ik
from spotgrasp.sim.kinematics import load_arm_chain
from spotgrasp.sim.robot import ArmTrajectory
from spotgrasp.sim.world import World

chain = load_arm_chain()


def limits(robot):
    jl = robot.arm_limits
    lo = np.where(np.isinf(jl.lower), -2 * np.pi, jl.lower)
    hi = np.where(np.isinf(jl.upper), 2 * np.pi, jl.upper)
    return ik.Limits(lo, hi, jl.velocity, np.full(7, 2.0))


def run(
    x=0.9,
    y=0.0,
    yaw=0.0,
    stiffness=None,
    damping=None,
    depth_below_top=0.05,
    force=100.0,
    approach="top",
    axis="depth",
    lateral=0.0,
    along=0.0,
    scale=1.0,
    verbose=False,
):
    scene = parse_scene(
        {
            "name": "t",
            "objects": [
                {"name": "bear", "class": "teddy_bear", "x": x, "y": y, "yaw": yaw, "scale": scale}
            ],
            "target": "bear",
            "sim": {"renderer": "tiny"},
        }
    )
    w = World(scene, settle=False)
    c = w.sim.client
    bear = w.objects["bear"]
    if stiffness:
        c.changeDynamics(bear, -1, contactStiffness=stiffness, contactDamping=damping)
    w.run(0.5)
    lo, hi = map(np.array, c.getAABB(bear))
    pose0 = w.object_pose("bear")
    z0 = pose0.position[2]
    top = hi[2]
    R_obj = pose0.rotation.as_matrix()
    depth_axis = R_obj[:, 1]
    width_axis = R_obj[:, 0]
    if approach == "top":
        zt = np.array([0, 0, -1.0])
        xt = depth_axis if axis == "depth" else width_axis
        xt = xt - xt.dot(zt) * zt
        xt /= np.linalg.norm(xt)
        p = (
            np.array([pose0.position[0], pose0.position[1], top - depth_below_top])
            + lateral * width_axis
            + along * depth_axis
        )
    Rt = np.column_stack([xt, np.cross(zt, xt), zt])
    base = w.robot.link_pose("body")
    T_body = base.inverse().matrix

    def to_body(pos, R):
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = pos
        return T_body @ T

    lim = limits(w.robot)
    q0 = w.robot.arm_positions()
    rng = np.random.default_rng(0)
    pre = to_body(p - 0.15 * zt, Rt)
    sols = ik.solve(
        chain, pre, limits=lim, is_valid=lambda q: True, seeds=[q0], rng=rng, reference=q0
    )
    if not sols:
        return {"err": "no ik pre", "lift": 0}
    qpre = sols[0]

    # straight line descent
    def line(qs, a, b, n=20):
        out = [qs]
        q = qs
        for s in np.linspace(0, 1, n)[1:]:
            pos = a + s * (b - a)
            q = ik.solve_one(chain, to_body(pos, Rt), q, lim)
            if q is None:
                return None
            out.append(q)
        return np.array(out)

    traj = w.robot.move_arm_to(qpre)
    w.run(traj.duration + 0.5)
    descent = line(qpre, p - 0.15 * zt, p)
    if descent is None:
        return {"err": "no ik line", "lift": 0}
    n = len(descent)
    T = 3.0
    w.robot.command_arm(ArmTrajectory(np.linspace(0, T, n), descent))
    w.run(T + 0.5)
    tool = w.robot.link_pose("tool_frame").position
    w.robot.close_gripper(force)
    w.run(1.0)
    opening_closed = w.robot.gripper_opening()
    lift = line(descent[-1], p, p + np.array([0, 0, 0.2]))
    w.robot.command_arm(ArmTrajectory(np.linspace(0, 3.0, len(lift)), lift))
    w.run(3.0)
    w.run(1.5)
    z1 = w.object_pose("bear").position[2]
    held = z1 - z0
    res = dict(
        lift=round(held, 3),
        opening=round(opening_closed, 4),
        tool_err=np.round(tool - p, 3).tolist(),
    )
    w.close()
    return res


if __name__ == "__main__":
    kw = json.loads(sys.argv[1]) if len(sys.argv) > 1 else {}
    t = time.time()
    print(kw, run(**kw), round(time.time() - t, 1), "s")
