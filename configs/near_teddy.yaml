# A bear 0.9 m ahead: the arm reaches it without Spot walking. No noise. For static grasps, and
# for the first look of a dynamic grasp turning down to a bear already near.
# Keys and units: see configs/scene.yaml.
name: near_teddy
seed: 3
robot:
  base: {x: 0.0, y: 0.0, yaw: 0.0}
  arm: look
objects:
  - {name: bear, class: teddy_bear, x: 0.9, y: 0.0, yaw: 0.0}
  - {name: duck1, class: duck, x: 1.1, y: 0.9, yaw: 0.8}
target: bear
noise: {base_tracking: none, depth: none}
