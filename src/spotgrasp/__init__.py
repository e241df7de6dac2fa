"""spotgrasp: dynamic grasping with a simulated Spot and Kinova Gen3."""

__version__ = "0.1.0"
