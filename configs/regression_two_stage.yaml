# Where the report's method fails and the closed loop does not (scene 2 of `spotgrasp bench
# --seed 0`): the bear 2.7 m ahead. While the arm swings to its hover, Spot overshoots its goal
# by ~0.6 m (the report's Table 5.4 "with arm motion"); the open-loop hover no longer fits and the
# front cameras no longer see the bear. `continuous` stops Spot at the grasp's stand-off instead.
name: regression_two_stage
seed: 1373042097
robot:
  base: {x: 0.0, y: 0.0, yaw: 0.0}
  arm: look
objects:
  - {name: bear, class: teddy_bear, x: 2.6958, y: -0.1839, yaw: 0.6364}
  - {name: duck1, class: duck, x: 3.0355, y: -1.1942, yaw: -0.1153}
  - {name: mug2, class: mug, x: 4.8060, y: 1.1536, yaw: -2.6808}
  - {name: box3, class: box, x: 4.2048, y: 2.6299, yaw: -0.7507}
target: bear
noise:
  base_tracking: seed
  depth: realistic
