# A bear 1.2 m ahead and 0.25 m to the right, inside the view of Spot's front-left body camera
# (it looks 33 deg to the right and 20 deg down; the bear is ~13 deg off its axis, ~0.9 m away,
# inside the 0.3-4 m depth range). No noise. For the Spot-camera detector and localisation.
# Keys and units: see configs/scene.yaml.
name: spot_camera_teddy
seed: 5
robot:
  base: {x: 0.0, y: 0.0, yaw: 0.0}
  arm: look
objects:
  - {name: bear, class: teddy_bear, x: 1.2, y: -0.25, yaw: 0.0}
  - {name: duck1, class: duck, x: 1.6, y: 0.9, yaw: 0.5}
target: bear
noise: {base_tracking: none, depth: none}
