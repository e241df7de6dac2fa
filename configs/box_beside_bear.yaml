# A bear 3 m ahead with a box 0.40 m beside it (to its right, across Spot's approach): the arm
# must grasp the bear without knocking the box (issue 24). Real-robot noise on.
# Keys and units: see configs/scene.yaml.
name: box_beside_bear
seed: 24
robot:
  base: {x: 0.0, y: 0.0, yaw: 0.0}
  arm: look
objects:
  - {name: bear, class: teddy_bear, x: 3.0, y: 0.3, yaw: 0.5}
  - {name: box1, class: box, x: 3.0, y: -0.1, yaw: 0.3}
target: bear
noise: {base_tracking: seed, depth: realistic}
