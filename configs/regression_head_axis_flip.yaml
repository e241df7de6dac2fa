# Where the bear's head read as two axes 51 deg apart at alternate looks (scene 170 of
# `spotgrasp bench --seed 0`, with the Spot detector at 288 x 384): the bear 4.7 m ahead, to the
# right. Spot reached its goal and the estimate was within 3 cm, but one look seeing the head
# turned re-chose the grasp, so the arm chased a new grasp at every look and timed out.
# `continuous` now re-chooses only when two looks in a row agree on the turn; the full-size Spot
# detector's views no longer flip here, so the scene now guards the whole grasp, not that rule.
name: regression_head_axis_flip
seed: 2038492996
robot:
  base: {x: 0.0, y: 0.0, yaw: 0.0}
  arm: look
objects:
  - {name: bear, class: teddy_bear, x: 4.640536568278222, y: -0.9590322684166538, yaw: 0.9929757145204494}
  - {name: box1, class: box, x: 2.182388737875594, y: 1.0125055353062662, yaw: -1.9936708594116561}
  - {name: duck2, class: duck, x: 2.565912481381576, y: 0.21700535930872855, yaw: -0.3895444302649196}
  - {name: mug3, class: mug, x: 1.6882731767630195, y: -1.4466315872903124, yaw: 0.22232887611337704}
target: bear
noise:
  base_tracking: seed
  depth: realistic
