# Wide bench family, seed 1, scene 5 (a development scene): a small bear 3.7 m ahead on a brown
# floor no detector was trained on. The wrist detector finds nothing from Spot's start; Spot
# steps ahead and looks again (tasks/dynamic_grasp.py, SEARCH_STEP), finds the bear and lifts it.
# Keys and units: see configs/scene.yaml.
name: regression_search_step
seed: 1411515725
robot:
  base: {x: 0.0, y: 0.0, yaw: 0.0}
  arm: look
objects:
  - {name: bear, class: teddy_bear, x: 3.6554, y: -0.7756, yaw: 2.4957, scale: 0.8816}
  - {name: mug1, class: mug, x: 4.1661, y: -1.3171, yaw: 1.0977}
  - {name: duck2, class: duck, x: 3.8234, y: -1.1877, yaw: 0.9069}
target: bear
noise: {base_tracking: seed, depth: realistic}
floor: {color: [0.55, 0.33, 0.18]}
light: {direction: [0.6, -1.0, 0.05], ambient: 0.9, diffuse: 0.5}
