# A bear 3.5 m ahead in a ring of six distractors 0.65-0.8 m from it: detection must pick the
# right object and the grasp must not knock the others. Real-robot noise on.
# Keys and units: see configs/scene.yaml.
name: clutter
seed: 11
robot:
  base: {x: 0.0, y: 0.0, yaw: 0.0}
  arm: look
objects:
  - {name: bear, class: teddy_bear, x: 3.5, y: 0.2, yaw: 0.3}
  - {name: duck1, class: duck, x: 3.0, y: 0.65, yaw: 0.0}
  - {name: duck2, class: duck, x: 4.1, y: -0.2, yaw: 2.1}
  - {name: mug1, class: mug, x: 3.05, y: -0.3, yaw: 1.0}
  - {name: mug2, class: mug, x: 3.95, y: 0.8, yaw: 0.5}
  - {name: box1, class: box, x: 3.5, y: -0.6, yaw: 0.2}
  - {name: box2, class: box, x: 3.45, y: 1.0, yaw: 0.9, scale: 0.8}
target: bear
noise: {base_tracking: seed, depth: realistic}
