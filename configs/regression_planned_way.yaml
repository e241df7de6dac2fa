# A servo stall that OMPL plans round, with compute charged (scene 52 of `spotgrasp bench
# --seed 0`): the bear 4.1 m ahead to the right, beside a box and two ducks. Spot stops short of
# its goal (its tracking error), the arm's straight pull towards the pre-grasp stalls, and
# `continuous` plans the way there with OMPL (seeded from the scene's seed and bounded by the
# states it checks, so the run replays: tests/test_dynamic_grasp.py).
# (configs/regression_blocked_arm.yaml, the stall this was first seen in, no longer stalls.)
name: regression_planned_way
seed: 110254383
robot:
  base: {x: 0.0, y: 0.0, yaw: 0.0}
  arm: look
objects:
  - {name: bear, class: teddy_bear, x: 3.942607260944032, y: -0.840205855749633, yaw: -0.9719925848063751}
  - {name: box1, class: box, x: 1.6632920257230437, y: -1.0345207120163253, yaw: -1.4314698540226325}
  - {name: duck2, class: duck, x: 3.415937661127508, y: -3.096917775909244, yaw: 1.0073095560560112}
  - {name: duck3, class: duck, x: 1.0298994622032938, y: -0.8394923786494692, yaw: -2.934697119217867}
target: bear
noise:
  base_tracking: seed
  depth: realistic
compute: {profile: onboard}
