# Where the arm's servo alone gets stuck (scene 80 of `spotgrasp bench --seed 0`): the bear
# 4.3 m ahead, to the right. Spot stops, the grasp is chosen again from where it stands, and the
# servo's straight pull in joint space towards the new pre-grasp is blocked 11-22 cm short of it;
# walking again changes nothing. `continuous` plans the arm's way there with OMPL instead.
# It stalled again once each wrist frame's depth was mapped for unnamed things (and charged
# for): the servo halted and an OMPL search planned the way (12.5 s). Since EGL draws no shadow
# map (a0cb181) the looks differ a little and it lifts in 7.9 s without a search;
# tests/test_dynamic_grasp.py replays box_on_the_way.yaml's stall instead.
name: regression_blocked_arm
seed: 646605056
robot:
  base: {x: 0.0, y: 0.0, yaw: 0.0}
  arm: look
objects:
  - {name: bear, class: teddy_bear, x: 4.122535019882755, y: -1.1548384874925846, yaw: 2.8981019920761906}
  - {name: duck1, class: duck, x: 3.8420187278813005, y: 1.0239494280819603, yaw: -0.9184311068810693}
  - {name: mug2, class: mug, x: 3.118054559908838, y: 2.8085665797542685, yaw: 2.2919217799205196}
target: bear
noise:
  base_tracking: seed
  depth: realistic
