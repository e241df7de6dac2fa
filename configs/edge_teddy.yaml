# A bear at the top edge of the wrist image: 4.3 m ahead, 4.0 m from the wrist camera in the look
# pose, whose view of the floor ends about there, so the border cuts its head (issue 24). Real-robot
# noise on. `spotgrasp localise --scene configs/edge_teddy.yaml` turns the camera to centre it.
# Keys and units: see configs/scene.yaml.
name: edge_teddy
seed: 11
robot:
  base: {x: 0.0, y: 0.0, yaw: 0.0}
  arm: look
objects:
  - {name: bear, class: teddy_bear, x: 4.3, y: 0.2, yaw: 0.6}
  - {name: duck1, class: duck, x: 2.6, y: -0.7, yaw: 1.0}
  - {name: box1, class: box, x: 3.4, y: 1.0, yaw: 0.3}
target: bear
noise: {base_tracking: seed, depth: realistic}
