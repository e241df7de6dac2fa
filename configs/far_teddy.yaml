# A bear 4.5 m ahead, beyond the wrist camera's reliable range from the start (report Table 5.1:
# 3.4 m from Spot's centre), with distractors on the way. Real-robot noise on.
# Keys and units: see configs/scene.yaml.
name: far_teddy
seed: 7
robot:
  base: {x: 0.0, y: 0.0, yaw: 0.0}
  arm: look
objects:
  - {name: bear, class: teddy_bear, x: 4.5, y: -0.3, yaw: 1.0}
  - {name: duck1, class: duck, x: 3.2, y: 0.8, yaw: 0.0}
  - {name: mug1, class: mug, x: 5.2, y: 0.9, yaw: 2.0}
  - {name: box1, class: box, x: 3.8, y: -1.4, yaw: 0.4}
target: bear
noise: {base_tracking: seed, depth: realistic}
