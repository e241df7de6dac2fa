"""Planning: grasp candidates, inverse kinematics, OMPL motion planning, where Spot should stop."""
