"""The behaviours: what the robot does in a scene, over the sim and the recorder."""
