"""The dynamic-grasp strategies: Spot walks to an object metres away and grasps it.

- sequential.py: walk with the arm still, stop, re-detect, plan, grasp;
- two_stage.py: the report's method, the arm hovering on the way, open loop;
- continuous.py: closed loop at the camera rate, grasping as Spot arrives (its arm in arm.py,
  its reach checks in reach.py).

Each runs over one Session (session.py: the robot, executor, planner, track and first look)
and has one frozen preset of its tuning; drive.py runs one by name and has the world judge it.
"""

STRATEGIES = ("sequential", "two-stage", "continuous")
