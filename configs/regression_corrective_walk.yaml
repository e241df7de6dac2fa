# Where a corrective walk once carried the reaching arm into the bear (scene 138 of
# `spotgrasp bench --seed 0`): Spot stops 36 cm beside its goal, the servo's solver stalls on
# another branch and no joints at the pre-grasp are free from there, so Spot is sent a short
# walk. An arm left reaching on the way ended 5 cm inside the bear's padded box and the wrist
# camera, inside it, saw no depth; `continuous` now gazes during the walk and reaches after it.
name: regression_corrective_walk
seed: 1067461772
robot:
  base:
    x: 0.0
    y: 0.0
    yaw: 0.0
  arm: look
objects:
- name: bear
  class: teddy_bear
  x: 2.863991792039711
  y: 0.800995135619198
  yaw: 2.4359179598870675
  scale: 1.0
- name: duck1
  class: duck
  x: 3.4151004231411157
  y: -1.3845634812315817
  yaw: -2.4950910663140453
  scale: 1.0
- name: box2
  class: box
  x: 4.2659113654140315
  y: 1.8022479650742904
  yaw: -0.47858429371440714
  scale: 1.0
- name: box3
  class: box
  x: 2.581975112909272
  y: -0.36625610975803896
  yaw: 1.4618202327865228
  scale: 1.0
target: bear
noise:
  base_tracking: seed
  depth: realistic
cameras:
  wrist: 5.0
  spot_left: 5.0
  spot_right: 5.0
floor:
  texture: checker_blue.png
  color:
  - 0.8
  - 0.8
  - 0.8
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
