"""Inverse kinematics of the 7-DoF arm: damped least squares from several seeds, limits kept,
collision-free solutions only, the one nearest the arm's current configuration first.

Pure numpy over the `ArmChain` read from the URDF; collisions are a plain `is_valid(q) -> bool`
from the planning scene, so this module knows nothing of pybullet.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from spotgrasp.planning.work import Work
from spotgrasp.sim.kinematics import ArmChain
from spotgrasp.sim.robot import JointLimits

StateValidity = Callable[[np.ndarray], bool]

POSITION_TOLERANCE = 1e-3  # m: well inside the pads' 0.022 m width (URDF finger boxes)
ANGLE_TOLERANCE = 0.01  # rad
MAX_ITERATIONS = 150
DAMPING = 0.05  # damped least squares lambda (m); keeps steps bounded near singularities
DAMPING_TERM = DAMPING**2 * np.eye(6)  # added to J J^T before each least-squares step
MAX_STEP = 0.3  # rad per iteration per joint
RANDOM_SEEDS = 12  # on top of the caller's seeds
LINE_STEP = 0.01  # m between IK solutions along straight tool segments
MAX_LINE_JUMP = 0.15  # rad per step: more means IK jumped to another branch mid-line
MAX_SOLUTIONS = 3  # enough to choose the least motion among branches, few enough to be fast
# Continuous joints (FACTS §1) bounded for planning to one turn either way; the Kinova has no
# cable stop, and +-2 pi keeps every IK branch near any start.
CONTINUOUS_BOUND = 2 * np.pi
# rad/s^2, estimate: Kinova publishes no acceleration limit; 2 rad/s^2 reaches the 1.4 rad/s
# limit in 0.7 s, gentle enough not to shake Spot (the report blames arm swing, FACTS §1, §5).
ARM_ACCELERATION = 2.0


@dataclass(frozen=True)
class Limits:
    """Joint bounds the planner and IK respect (continuous ones bounded: `planning_limits`)."""

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


def planning_limits(joint_limits: JointLimits) -> Limits:
    """The sim's URDF limits with continuous joints bounded and an acceleration limit added."""
    lower = np.where(np.isinf(joint_limits.lower), -CONTINUOUS_BOUND, joint_limits.lower)
    upper = np.where(np.isinf(joint_limits.upper), CONTINUOUS_BOUND, joint_limits.upper)
    acceleration = np.full(len(lower), ARM_ACCELERATION)
    return Limits(lower, upper, np.asarray(joint_limits.velocity), acceleration)


def _rz(c: float, s: float) -> np.ndarray:
    """The turn about z whose cosine and sine are c and s."""
    return np.array(
        [[c, -s, 0.0, 0.0], [s, c, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
    )


def forward_frames(chain: ArmChain, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joint frames (7x4x4, before each joint's own rotation) and the tool frame, in the body."""
    frames = np.empty((7, 4, 4))
    cosines, sines = np.cos(q), np.sin(q)
    t = chain.mount
    for i in range(7):
        t = t @ chain.origins[i]
        frames[i] = t
        t = t @ _rz(cosines[i], sines[i])
    return frames, t @ chain.tool


def forward(chain: ArmChain, q: np.ndarray) -> np.ndarray:
    """The tool frame (4x4) in Spot's body frame."""
    return forward_frames(chain, q)[1]


def jacobian(frames: np.ndarray, tool: np.ndarray) -> np.ndarray:
    """Geometric Jacobian (6x7): linear rows then angular rows, body frame."""
    (ax, ay, az), (lx, ly, lz) = frames[:, :3, 2].T, (tool[:3, 3] - frames[:, :3, 3]).T
    out = np.empty((6, 7), order="F")  # np.vstack's layout: J^T e sums as it did
    out[0], out[1], out[2] = ay * lz - az * ly, az * lx - ax * lz, ax * ly - ay * lx  # axis x lever
    out[3], out[4], out[5] = ax, ay, az
    return out


def pose_error(target: np.ndarray, tool: np.ndarray) -> np.ndarray:
    """(position error, rotation vector error) from the tool to the target."""
    r = target[:3, :3] @ tool[:3, :3].T
    axis = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    sin2 = np.linalg.norm(axis)  # 2 sin(angle)
    cos = (np.trace(r) - 1.0) / 2.0
    if sin2 < 1e-9:  # no rotation, or a half turn: scipy handles the half turn's axis
        rotation = Rotation.from_matrix(r).as_rotvec()
    else:
        rotation = axis / sin2 * np.arctan2(sin2 / 2.0, cos)
    return np.concatenate([target[:3, 3] - tool[:3, 3], rotation])


def dls_step(
    chain: ArmChain, q: np.ndarray, target: np.ndarray, limits: Limits
) -> tuple[np.ndarray, np.ndarray]:
    """The tool's pose error at `q` (position, rotation vector) and one damped-least-squares
    step from `q` towards `target` (4x4, body frame), limits kept."""
    frames, tool = forward_frames(chain, q)
    error = pose_error(target, tool)
    j = jacobian(frames, tool)
    step = j.T @ np.linalg.solve(j @ j.T + DAMPING_TERM, error)
    return error, np.clip(q + np.clip(step, -MAX_STEP, MAX_STEP), limits.lower, limits.upper)


def solve_one(
    chain: ArmChain, target: np.ndarray, seed: np.ndarray, limits: Limits, work: Work | None = None
) -> np.ndarray | None:
    """One damped-least-squares descent from `seed`; None if it does not converge. Each
    iteration is tallied in `work`."""
    q = np.clip(np.asarray(seed, dtype=float), limits.lower, limits.upper)
    for _ in range(MAX_ITERATIONS):
        if work is not None:
            work.ik_iterations += 1
        error, q_next = dls_step(chain, q, target, limits)
        if (
            np.linalg.norm(error[:3]) < POSITION_TOLERANCE
            and np.linalg.norm(error[3:]) < ANGLE_TOLERANCE
        ):
            return q
        q = q_next
    return None


def solve(
    chain: ArmChain,
    target: np.ndarray,
    *,
    limits: Limits,
    is_valid: StateValidity,
    seeds: Sequence[np.ndarray],
    rng: np.random.Generator,
    reference: np.ndarray,
    random_seeds: int = RANDOM_SEEDS,
    max_solutions: int = MAX_SOLUTIONS,
    work: Work | None = None,
) -> list[np.ndarray]:
    """Collision-free solutions for a tool pose (4x4, body frame), nearest to `reference` first.

    The caller's seeds (e.g. the current configuration) come first so that a small change in the
    target gives a small change in the answer; random seeds find the other branches. The
    iterations and collision checks are tallied in `work`.
    """
    if work is not None:
        is_valid = work.counted(is_valid)
    randoms = rng.uniform(limits.lower, limits.upper, size=(random_seeds, len(limits.lower)))
    found: list[np.ndarray] = []
    for seed in [*seeds, *randoms]:
        q = solve_one(chain, target, seed, limits, work)
        if q is None or not is_valid(q):
            continue
        if all(np.max(np.abs(q - other)) > 1e-3 for other in found):
            found.append(q)
        if len(found) >= max_solutions:
            break
    return sorted(found, key=lambda q: joint_distance(q, reference))


def joint_distance(a: np.ndarray, b: np.ndarray) -> float:
    """How much the arm must move: the largest joint travel (rad)."""
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))))


def straight_line(
    chain: ArmChain,
    q_start: np.ndarray,
    target: np.ndarray,
    limits: Limits,
    is_valid: StateValidity,
    *,
    step: float = LINE_STEP,
    work: Work | None = None,
) -> np.ndarray | None:
    """Joint waypoints that move the tool along a straight line to `target` (4x4, body frame),
    orientation interpolated; None if IK fails, a joint jumps (a branch change) or a state
    collides. Approach and lift are such segments, so the fingers meet the object head-on.
    The iterations and collision checks are tallied in `work`."""
    if work is not None:
        is_valid = work.counted(is_valid)
    start = forward(chain, q_start)
    count = max(int(np.ceil(np.linalg.norm(target[:3, 3] - start[:3, 3]) / step)), 1)
    turn = Rotation.from_matrix(target[:3, :3] @ start[:3, :3].T).as_rotvec()
    out, q = [np.asarray(q_start, dtype=float)], np.asarray(q_start, dtype=float)
    for s in np.linspace(0.0, 1.0, count + 1)[1:]:
        pose = np.eye(4)
        pose[:3, :3] = Rotation.from_rotvec(s * turn).as_matrix() @ start[:3, :3]
        pose[:3, 3] = start[:3, 3] + s * (target[:3, 3] - start[:3, 3])
        nxt = solve_one(chain, pose, q, limits, work)
        if nxt is None or np.max(np.abs(nxt - q)) > MAX_LINE_JUMP or not is_valid(nxt):
            return None
        out.append(nxt)
        q = nxt
    return np.asarray(out)
