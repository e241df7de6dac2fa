"""From an object estimate to a full arm plan: candidates -> IK -> straight approach and lift ->
OMPL transit -> timed trajectories. The first failure reason that ends the search is kept.

Candidates are ranked, among those the arm can do, by how little the arm must move (largest
joint travel from where it is) plus a small penalty per degree of tilt, so that a small change
in the scene gives a small change in the motion.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from spotgrasp.geometry import SE2, Pose
from spotgrasp.perception.maps.obstacles import ObstacleMap
from spotgrasp.planning import ik, motion
from spotgrasp.planning.grasps import GENERATORS, GraspCandidate, ObjectEstimate, footprint
from spotgrasp.planning.pace import DESCEND_SPEED, LIFT_SPEED
from spotgrasp.planning.work import Work
from spotgrasp.sim.kinematics import ArmChain
from spotgrasp.sim.planning_scene import OBJECT_PADDING, PlanningScene
from spotgrasp.sim.robot import ArmTrajectory

LIFT = 0.20  # m straight up after closing: 2x the 0.10 m success height (DESIGN §1)
TILT_PENALTY = 0.5  # rad of joint travel worth one radian of tilt: prefer top-down
FEASIBLE_ENOUGH = 3  # stop once this many candidates are feasible: choose among them
MIN_SEARCH_SHARE = 0.05  # of OMPL's check budget: what a later candidate's search has at least
# m from joint_2's axis to the tool frame: the 0.9026 m shoulder-flange reach (FACTS §1) plus
# the tool frame's 0.14 m; farther pre-grasps are rejected before IK.
REACH = 0.9026 + 0.14
CANDIDATE_SEEDS = 5  # random IK seeds per candidate, after the current configuration


@dataclass(frozen=True)
class GraspPlan:
    candidate: GraspCandidate
    transit: ArmTrajectory  # current configuration -> pre-grasp
    approach: ArmTrajectory  # pre-grasp -> grasp, a straight tool line
    lift: ArmTrajectory  # grasp -> LIFT above, a straight tool line
    joint_waypoints: int  # OMPL transit waypoints + line states
    planning_time_s: float  # wall time
    candidates: list[GraspCandidate] = field(default_factory=list)
    ee_path: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))


@dataclass(frozen=True)
class PlanFailure:
    reason: str  # unreachable | planning_failed
    planning_time_s: float
    candidates: list[GraspCandidate] = field(default_factory=list)


def body_matrix(chain: ArmChain, body: SE2 | Pose, pose: Pose) -> np.ndarray:
    """An odom pose expressed in Spot's body frame (the arm chain's root). `body` is a stance
    (SE(2): Spot standing there, level) or odometry's whole body pose (6-DoF: as it sways)."""
    odom_body = body.to_pose(chain.body_height) if isinstance(body, SE2) else body
    return (odom_body.inverse() @ pose).matrix


class GraspPlanner:
    """Owns the planning scene; one `plan()` per estimate. With `obstacles` (the run's map of
    the other perceived objects), every estimate put into the scene brings them as they are
    estimated now. `work` tallies every IK iteration and collision check its searches (and
    those handed its scene) make, for the clock to charge."""

    def __init__(
        self,
        chain: ArmChain,
        limits: ik.Limits,
        *,
        seed: int = 0,
        obstacles: ObstacleMap | None = None,
    ):
        self.chain = chain
        self.limits = limits
        self.obstacles = obstacles
        self.scene = PlanningScene()
        self.rng = np.random.default_rng(seed)
        self.work = Work()
        # joint_2's axis in the body frame: reach is measured from there (FACTS §1)
        self.shoulder = ik.forward_frames(chain, np.zeros(7))[0][1][:3, 3]

    def close(self) -> None:
        self.scene.close()

    def set_object(self, estimate: ObjectEstimate) -> None:
        """The target, and the other objects as now estimated."""
        box = footprint(estimate.points)
        self.scene.set_object(
            centre=box.centre, half_extents=box.half_extents, yaw=box.yaw, padding=OBJECT_PADDING
        )
        if self.obstacles is not None:
            seen = self.obstacles.obstacles(target=estimate.position)
            self.scene.set_obstacles((o.centre, o.half_extents) for o in seen)

    def plan(
        self,
        estimate: ObjectEstimate,
        *,
        base: SE2,
        q_now: np.ndarray,
        generator: str = "pose_aware",
    ) -> GraspPlan | PlanFailure:
        """The first feasible candidate (least arm motion first) that OMPL finds a transit
        to; the searches share one check budget, seeded from the planner's seed."""
        started = time.perf_counter()
        candidates, feasible = self.feasible(estimate, base=base, q_now=q_now, generator=generator)
        free = self.scene.collision_fn()
        if not feasible:
            return PlanFailure("unreachable", time.perf_counter() - started, candidates)
        checks = 0
        for candidate, approach, lift in feasible:
            budget = max(motion.MAX_CHECKS - checks, int(MIN_SEARCH_SHARE * motion.MAX_CHECKS))
            path = motion.plan(
                q_now,
                approach[0],
                free,
                self.limits,
                seed=self.ompl_seed(),
                max_checks=budget,
                work=self.work,
            )
            checks += budget if path is None else path.checks
            if path is None:
                continue
            transit = motion.time_parametrise(path.waypoints, self.limits)
            descent = float(np.linalg.norm(candidate.pose.position - candidate.pre_grasp.position))
            return GraspPlan(
                candidate=candidate,
                transit=transit,
                approach=motion.time_parametrise_line(
                    approach, self.limits, length=descent, tool_speed=DESCEND_SPEED
                ),
                lift=motion.time_parametrise_line(
                    lift, self.limits, length=LIFT, tool_speed=LIFT_SPEED
                ),
                joint_waypoints=len(path.waypoints) + len(approach) + len(lift) - 2,
                planning_time_s=time.perf_counter() - started,
                candidates=candidates,
                ee_path=self._ee_path(base, [transit.positions, approach, lift]),
            )
        return PlanFailure("planning_failed", time.perf_counter() - started, candidates)

    def ompl_seed(self) -> int:
        """A seed for one OMPL search, drawn from the planner's (the scene's) seed."""
        return int(self.rng.integers(1, 2**31))

    def prepare(self, estimate: ObjectEstimate, base: SE2):
        """Put the planning scene where Spot and the object are believed to be; returns the
        free-space validity function."""
        self.scene.set_base(base)
        self.set_object(estimate)
        return self.scene.collision_fn()

    def feasible(
        self,
        estimate: ObjectEstimate,
        *,
        base: SE2,
        q_now: np.ndarray,
        generator: str = "pose_aware",
        enough: int = FEASIBLE_ENOUGH,
    ) -> tuple[list[GraspCandidate], list[tuple[GraspCandidate, np.ndarray, np.ndarray]]]:
        """All candidates, and up to `enough` the arm can do from `base` as (candidate, approach
        line, lift line), least arm motion first. The planning scene is left at `base`."""
        free = self.prepare(estimate, base)
        touching = self.scene.collision_fn(touch_object=True)
        candidates = GENERATORS[generator](estimate, np.array([base.x, base.y]))
        scored = []
        for candidate in candidates:
            lines = self._lines(candidate, base, q_now, free, touching)
            if lines is not None:
                score = ik.joint_distance(lines[0][0], q_now) + TILT_PENALTY * candidate.tilt
                scored.append((score, candidate, *lines))
                if len(scored) >= enough or generator == "spherical":
                    break  # the report's pipeline takes the first feasible candidate
        scored.sort(key=lambda item: item[0])
        return candidates, [item[1:] for item in scored]

    def _lines(self, candidate, base, q_now, free, touching):
        """IK at the pre-grasp, then the straight approach and lift; None if any part fails."""
        pre = body_matrix(self.chain, base, candidate.pre_grasp)
        if np.linalg.norm(pre[:3, 3] - self.shoulder) > REACH:
            return None  # beyond the arm's reach: skip IK
        solutions = ik.solve(
            self.chain,
            pre,
            limits=self.limits,
            is_valid=free,
            seeds=[q_now],
            rng=self.rng,
            reference=q_now,
            random_seeds=CANDIDATE_SEEDS,
            work=self.work,
        )
        for q_pre in solutions:
            approach = ik.straight_line(
                self.chain,
                q_pre,
                body_matrix(self.chain, base, candidate.pose),
                self.limits,
                touching,
                work=self.work,
            )
            if approach is None:
                continue
            lifted = candidate.pose.matrix.copy()
            lifted[2, 3] += LIFT
            lift = ik.straight_line(
                self.chain,
                approach[-1],
                body_matrix(self.chain, base, Pose.from_matrix(lifted)),
                self.limits,
                touching,
                work=self.work,
            )
            if lift is not None:
                return approach, lift
        return None

    def _ee_path(self, base: SE2, segments: list[np.ndarray]) -> np.ndarray:
        to_odom = base.to_pose(self.chain.body_height).matrix
        points = [
            (to_odom @ ik.forward(self.chain, q))[:3, 3] for seg in segments for q in seg[::2]
        ]
        return np.asarray(points)
