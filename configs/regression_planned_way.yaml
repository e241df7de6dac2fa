# A servo stall that OMPL plans round, with compute charged and the gait's sway on (scene 5 of
# `spotgrasp bench --seed 0`). The arm's straight pull towards the pre-grasp stalls, and
# `continuous` plans the way there with an OMPL search (seeded from the scene's seed and bounded
# by the states it checks, so the run replays: tests/test_dynamic_grasp.py). Scene 52, the stall
# this file held before Spot's body swayed, no longer plans; configs/regression_blocked_arm.yaml,
# where the stall was first seen, no longer stalls.
name: regression_planned_way
seed: 1598663983
robot:
  base:
    x: 0.0
    y: 0.0
    yaw: 0.0
  arm: look
objects:
- name: bear
  class: teddy_bear
  x: 3.4534205903070188
  y: 0.11516289394139559
  yaw: -0.5564505910406559
  scale: 1.0
- name: mug1
  class: mug
  x: 2.603577513713056
  y: -1.5079959373738645
  yaw: 1.6145247405484575
  scale: 1.0
- name: mug2
  class: mug
  x: 2.227423643182192
  y: 2.0224850255134363
  yaw: 2.764125918301578
  scale: 1.0
target: bear
noise:
  base_tracking: seed
  depth: realistic
  sway: 1.0
  tracking_scale: 1.0
cameras:
  wrist: 5.0
  spot_left: 5.0
  spot_right: 5.0
  images: consumer
floor:
  texture: checker_blue.png
  color:
  - 0.8
  - 0.8
  - 0.8
physics:
  pad_friction: 1.5
  bear_mass: 0.25
  bear_model: plush
light:
  direction:
  - 0.4
  - 0.3
  - 1.0
  ambient: 0.6
  diffuse: 0.5
  specular: 0.1
  shadows: false
sim:
  timestep: 0.004166666666666667
  renderer: auto
compute:
  profile: onboard
  scale: 1.0
