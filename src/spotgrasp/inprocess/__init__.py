"""The runs in this process: the simulated world built from a scene, wrapped as the `Robot` the
tasks drive (sim/simulated.py), judged by the world's own ground truth and recorded by a
`RunLogger` bound to it. Beside spotgrasp/deploy.py (the same tasks on a Spot over its SDK), the
one place that puts the simulation and the tasks together."""
