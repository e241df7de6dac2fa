# A bear 0.9 m ahead, within the arm's reach, with a box 0.40 m beside it (to its right): the
# stationary grasp must lift the bear without knocking the box (issue 24). Realistic depth.
# Keys and units: see configs/scene.yaml.
name: box_beside_bear_static
seed: 24
robot:
  base: {x: 0.0, y: 0.0, yaw: 0.0}
  arm: look
objects:
  - {name: bear, class: teddy_bear, x: 0.9, y: 0.0, yaw: 0.0}
  - {name: box1, class: box, x: 0.9, y: -0.4, yaw: 0.3}
target: bear
noise: {base_tracking: none, depth: realistic}
