"""The arm's kinematic chain read from our URDF, as plain numpy data for the planning layer.

Planning must not import pybullet, yet IK needs the chain: this reads the joint origins of
body -> joint_1 .. joint_7 -> tool_frame once from the same URDF the simulator loads, so there is
one source of the numbers (FACTS.md §1).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from spotgrasp.geometry import Pose
from spotgrasp.sim.robot import ARM_JOINTS, BODY_LINK, TOOL_LINK, URDF_PATH


@dataclass(frozen=True)
class ArmChain:
    """Fixed transforms around seven revolute joints (all about their own +z, FACTS §1).

    `origins[i]` is joint i's frame in its parent link; `mount` is the body -> base_link chain
    before joint_1's origin; `tool` is the bracelet -> tool_frame chain after joint_7.
    """

    mount: np.ndarray  # 4x4
    origins: np.ndarray  # 7x4x4
    tool: np.ndarray  # 4x4
    body_height: float  # m, body frame above the odom floor while standing (docs/robot.md)


def _origin(joint: ET.Element) -> np.ndarray:
    node = joint.find("origin")
    xyz = [float(v) for v in node.get("xyz", "0 0 0").split()] if node is not None else [0] * 3
    rpy = [float(v) for v in node.get("rpy", "0 0 0").split()] if node is not None else [0] * 3
    return Pose.from_xyz_rpy(tuple(xyz), tuple(rpy)).matrix


def load_arm_chain(urdf: Path = URDF_PATH) -> ArmChain:
    """Walk the URDF from Spot's body to the tool frame."""
    joints = {j.find("child").get("link"): j for j in ET.parse(urdf).getroot().iter("joint")}
    path: list[ET.Element] = []
    link = TOOL_LINK
    while link != BODY_LINK:
        joint = joints[link]
        path.append(joint)
        link = joint.find("parent").get("link")
    path.reverse()
    names = [j.get("name") for j in path]
    first, last = names.index(ARM_JOINTS[0]), names.index(ARM_JOINTS[-1])
    mount = np.eye(4)
    for joint in path[:first]:
        mount = mount @ _origin(joint)
    tool = np.eye(4)
    for joint in path[last + 1 :]:
        tool = tool @ _origin(joint)
    origins = np.stack([_origin(j) for j in path[first : last + 1]])
    standing = np.eye(4)  # the body in odom with every virtual joint at zero: Spot standing
    link = BODY_LINK
    while link in joints:
        standing = _origin(joints[link]) @ standing
        link = joints[link].find("parent").get("link")
    height = float(standing[2, 3])
    return ArmChain(mount=mount, origins=origins, tool=tool, body_height=height)
