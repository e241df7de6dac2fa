# The shipped demo scene (configs/scene.yaml) with seed 1: compute charged, sway on, Spot's
# Table 5.4 tracking error. The continuous servo's straight pull towards the pre-grasp stalls
# and, after STUCK_TIME, an OMPL search plans the way round (the run's log says "the servo is
# blocked; following a planned way"); it lifts in about 14.5 s against 6-8 s for seeds 0 and 2.
# tests/test_dynamic_grasp.py replays it to the same outcome and grasp time.
# Keys and units: see configs/scene.yaml.
name: regression_stalled_servo
seed: 1
robot:
  base: {x: 0.0, y: 0.0, yaw: 0.0}
  arm: look
objects:
  - {name: bear, class: teddy_bear, x: 3.0, y: 0.3, yaw: 0.5}
  - {name: duck1, class: duck, x: 2.2, y: -0.9, yaw: 1.2}
  - {name: mug1, class: mug, x: 3.4, y: 1.5, yaw: 0.0}
  - {name: box1, class: box, x: 4.2, y: -0.6, yaw: 0.3, scale: 1.2}
target: bear
noise: {base_tracking: seed, depth: realistic}
