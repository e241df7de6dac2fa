# The default spotgrasp scene: Spot at the origin, a teddy bear 3 m ahead among three distractors,
# with the real robot's errors switched on. Copy this file to make your own scene; every key below
# except `name`, `objects` and `target` is optional and shows its default unless marked otherwise.
# Units: metres, radians, seconds, hertz. Frame: odom, x forward from Spot's start, y to its left,
# z up; yaw is counter-clockwise about z. An unknown or misspelt key is an error.

name: default                # free text, copied into results and recordings (required)
seed: 0                      # integer >= 0; all randomness in a run derives from it

robot:
  base: {x: 0.0, y: 0.0, yaw: 0.0}   # Spot's body pose at the start (m, m, rad)
  arm: look                  # look | home | a list of 7 joint angles in rad (joint_1..joint_7);
                             # in `look` the wrist camera sees the floor ~1.5 m to 5 m ahead

# Objects rest on the floor: the simulator finds their height, so there is no z.
#   name   unique; letters, digits, '_' or '-' (used in recordings and results)
#   class  teddy_bear | duck | mug | box
#   x, y   position (m); yaw heading (rad, default 0)
#   scale  size as a multiple of the class's nominal size, > 0 and <= 3 (default 1.0)
# Keep objects >= 0.8 m from Spot's body centre and >= 0.35 m from each other.
objects:
  - {name: bear, class: teddy_bear, x: 3.0, y: 0.3, yaw: 0.5}
  - {name: duck1, class: duck, x: 2.2, y: -0.9, yaw: 1.2}
  - {name: mug1, class: mug, x: 3.4, y: 1.5, yaw: 0.0}
  - {name: box1, class: box, x: 4.2, y: -0.6, yaw: 0.3, scale: 1.2}

target: bear                 # the name of the object to grasp (required)

noise:
  base_tracking: seed        # none | seed: Spot misses its walking goals as the real one did
                             # (drawn from the seed, calibrated on the report's Table 5.4)
  depth: realistic           # none | realistic: depth images get the real cameras' noise and holes
                             # (default of both: none)
  sway: 1.0                  # >= 0: scale on the body's estimated sway while walking (roll,
                             # pitch, heave at the gait's rates; docs/robot.md); 0 = none
  tracking_scale: 1.0        # >= 0: scale on the tracking error's means and spreads (with
                             # base_tracking: seed); 0 = Spot stops exactly where sent
  odometry_drift: 0.0        # 0-0.1: odometry's error per metre walked (0.01: 1 cm and 0.29 deg
                             # a metre; sim/odometry.py); 0 = odometry is the truth

cameras:                     # render rate per camera in Hz (image and depth together); 0 = off
  wrist: 5.0                 # the arm's RGB-D camera
  spot_left: 5.0             # Spot's front-left grayscale + depth camera (it looks front-right)
  spot_right: 5.0            # Spot's front-right camera (it looks front-left)
  images: consumer           # consumer: each image rendered at the size its detector reads
                             # (the wrist's at 512x288); sensor: at the sensor's full resolution

floor:
  texture: checker_blue.png  # a file in pybullet_data, or a path; null = plain colour
  color: [0.8, 0.8, 0.8]     # RGB, each in [0, 1]; tints the texture

light:                       # the renderer's one directional light
  direction: [0.4, 0.3, 1.0] # towards the light; any non-zero length
  ambient: 0.6               # each in [0, 1]
  diffuse: 0.5
  specular: 0.1
  shadows: false             # true | false

physics:                     # estimates no source gives, varied by `spotgrasp bench sensitivity`
  pad_friction: 1.5          # the finger pads' lateral friction, > 0 and <= 5
  bear_mass: 0.25            # kg, > 0 and <= 2: a plush of the report's size
  bear_model: plush          # plush: centre of mass low and towards the legs (its stuffing sits),
                             # rolling friction 0.03 (cloth does not roll); uniform: uniform
                             # density over the bear's collision hulls, pybullet's default rolling
                             # friction (0)

sim:
  timestep: 0.004166666666666667  # physics step in s (1/240), > 0 and <= 0.01
  renderer: auto             # auto (EGL when it loads, else TinyRenderer) | egl | tiny

compute:                     # what the robot's computers cost on the simulated clock: a camera
                             # frame's detections, a grasp choice, a base goal, an OMPL plan are
                             # usable only after their latency, commands reach Spot and the arm
                             # after theirs, and physics runs on meanwhile (tasks/compute.py
                             # names each latency and its source)
  profile: onboard           # onboard: the robot's own computers (Jetson detecting at 24 FPS,
                             #   Spot CORE planning), fixed numbers: a seed replays
                             # none: nothing charged (for comparison)
                             # measured: the wall time each computation takes on this machine
  scale: 1.0                 # multiplies every latency, >= 0 and <= 10 (the sensitivity sweep)
