# A servo stall that OMPL plans round, with compute charged and the gait's sway on: the default
# scene (configs/scene.yaml) as it runs once Spot's body sways. The arm, reaching while Spot walks,
# is left stalled when Spot stands, and `continuous` plans the way to the pre-grasp with OMPL
# (6.1 s with `noise.sway: 0`, 13.3 s with it). OMPL is seeded from the scene's seed and bounded by
# the states it checks, so the run replays: tests/test_dynamic_grasp.py. When the sway's stall is
# fixed, this scene no longer plans, and the replay test needs another that does.
name: regression_sway_stall
seed: 0
robot:
  base: {x: 0.0, y: 0.0, yaw: 0.0}
  arm: look
objects:
- {name: bear, class: teddy_bear, x: 3.0, y: 0.3, yaw: 0.5}
- {name: duck1, class: duck, x: 2.2, y: -0.9, yaw: 1.2}
- {name: mug1, class: mug, x: 3.4, y: 1.5, yaw: 0.0}
- {name: box1, class: box, x: 4.2, y: -0.6, yaw: 0.3, scale: 1.2}
target: bear
noise: {base_tracking: seed, depth: realistic, sway: 1.0, tracking_scale: 1.0}
cameras: {wrist: 5.0, spot_left: 5.0, spot_right: 5.0, images: consumer}
floor:
  texture: checker_blue.png
  color: [0.8, 0.8, 0.8]
light:
  direction: [0.4, 0.3, 1.0]
  ambient: 0.6
  diffuse: 0.5
  specular: 0.1
  shadows: false
physics: {pad_friction: 1.5, bear_mass: 0.25, bear_model: plush}
sim: {timestep: 0.004166666666666667, renderer: auto}
compute: {profile: onboard, scale: 1.0}
