# A box (twice the catalogue size: a smaller one passes between Spot's legs) on the straight
# line halfway to a bear 3.2 m ahead: Spot must walk round it, not
# through it (issue 24; the continuous grasp once pushed such a box 49 cm). Real-robot noise on.
# Keys and units: see configs/scene.yaml.
name: box_on_the_way
seed: 24
robot:
  base: {x: 0.0, y: 0.0, yaw: 0.0}
  arm: look
objects:
  - {name: bear, class: teddy_bear, x: 3.2, y: 0.0, yaw: 0.5}
  - {name: box1, class: box, x: 1.6, y: 0.0, yaw: 0.3, scale: 2.0}
target: bear
noise: {base_tracking: seed, depth: realistic}
