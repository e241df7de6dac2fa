"""Localisation: a box and its depth image to a point in the odom frame with its covariance
(localise.py, with what it knows beforehand in localise_config.py), the floor ray (floor_ray.py),
boxes the image border cuts (border.py), the class shape fitted to depth points (shape_fit.py),
and the frames fused into one estimate (fusion.py)."""
