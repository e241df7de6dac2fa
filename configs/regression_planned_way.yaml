# Scene 5 of `spotgrasp bench --seed 0`, with compute charged and the gait's sway on. The
# continuous servo's straight pull towards the pre-grasp stalled here and an OMPL search planned
# the way round, until boxes cut by the image's border were localised (then it lifts in 8.8 s
# without a search). tests/test_dynamic_grasp.py replays its continuous grasp to the same grasp
# time. No shipped scene stalls the continuous servo now.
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
