# Where Spot's obstacle avoidance held it off its goal (scene 13 of `spotgrasp bench --seed 0`):
# the box beside the bear, seen from afar, is a wide keep-out, and Spot stands 7 cm from the
# sequential strategy's goal, "near" it for good. The walk once waited out its 30 s and the run
# ended `base_timeout`; a walk now ends where Spot stands held near its goal for a second.
# Keys and units: see configs/scene.yaml.
name: regression_held_walk
seed: 1296620023
robot:
  base: {x: 0.0, y: 0.0, yaw: 0.0}
  arm: look
objects:
  - {name: bear, class: teddy_bear, x: 3.799966546138654, y: -1.0532825449848797, yaw: -0.46718621536755345}
  - {name: mug1, class: mug, x: 4.144666939170235, y: 0.9790961761464809, yaw: 0.6112256464902175}
  - {name: mug2, class: mug, x: 4.7518502715821205, y: -2.3992769628259407, yaw: -0.017630142544864835}
  - {name: box3, class: box, x: 3.7014346497840904, y: -0.36097279432993357, yaw: -0.4140266606492493}
target: bear
noise: {base_tracking: seed, depth: realistic}
