"""Benchmarks: numbers that move with the machine go here, never into tests.

Each benchmark writes `<name>.json` (every number, with the machine, commit and seeds) and
`<name>.md` (a short table) under the output folder, so runs can be compared run against run.
One module per benchmark: dynamic.py (the dynamic grasp, over the scene families of dynamic.py
and wide.py, broken down by categories.py), sensitivity.py (one estimate changed at a time),
spot_sdk.py (in-process against over serve-spot), grasp.py (planning speed, the stationary
grasp map), localisation.py and borders.py (the localiser), sim_speed.py (the simulator). The
detectors' own evaluation lives beside them in perception/ (evaluate.py, photo_bench.py).
"""
