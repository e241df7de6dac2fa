# Where Spot's tracking error would walk it over the bear (scene 175 of `spotgrasp bench
# --seed 0`): the bear 3.2 m ahead, to the left. Spot drifts 0.3 m aside and would pass its goal
# by 0.5 m, pushing the bear 17 cm with its legs; `continuous` stops it before the bear comes
# under its body.
name: regression_drift_into_bear
seed: 1025896341
robot:
  base: {x: 0.0, y: 0.0, yaw: 0.0}
  arm: look
objects:
  - {name: bear, class: teddy_bear, x: 3.1280340010257066, y: 0.7624863200304386, yaw: -2.4615829574670514}
  - {name: duck1, class: duck, x: 3.9795925742819422, y: -0.9397391414395558, yaw: 1.536725784281474}
  - {name: duck2, class: duck, x: 1.8716270249965812, y: 1.6889814294690926, yaw: -2.2717979676250923}
target: bear
noise:
  base_tracking: seed
  depth: realistic
