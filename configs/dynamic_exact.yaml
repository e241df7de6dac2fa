# A dynamic grasp without the real robot's errors: the bear 3.4 m ahead and a little left, two
# distractors off the walking line; Spot walks exactly to its goals and depth is exact.
# `spotgrasp grasp-dynamic --scene configs/dynamic_exact.yaml --strategy continuous`
name: dynamic_exact
seed: 11
robot:
  base: {x: 0.0, y: 0.0, yaw: 0.0}
  arm: look
objects:
  - {name: bear, class: teddy_bear, x: 3.4, y: 0.5, yaw: -0.7}
  - {name: duck1, class: duck, x: 2.4, y: -1.0, yaw: 0.4}
  - {name: box1, class: box, x: 4.4, y: 1.6, yaw: 0.9}
target: bear
noise:
  base_tracking: none
  depth: none
