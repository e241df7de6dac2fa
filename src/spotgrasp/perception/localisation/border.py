"""Boxes cut by the image border: which of their edges the border hides, and the object's whole
box completed across a hidden side from the class's nominal width (issue 24).

A detector draws the visible part of an object the border cuts. Its hidden edges say nothing
of where the object ends, so the localiser (localise.py) replaces what they would
have measured by the class's nominal size, with that size's spread as the error. Edges are in
the order of the box's edge midpoints in `localise`: y0, y1, x0, x1 (raw image pixels; Spot's
raw images are rolled, so which one is the object's top is for the viewing rays to say).
"""

from __future__ import annotations

import numpy as np

from spotgrasp.geometry import Intrinsics

EDGE_NAMES = ("top", "bottom", "left", "right")  # of the raw image, in edge order
EDGE_COORD = (1, 3, 0, 2)  # each edge's index in an (x0, y0, x1, y1) box
NO_CUT = np.zeros(4, bool)


def cut_edges(box: np.ndarray, lens: Intrinsics, margin_px: float) -> np.ndarray:
    """Which edges (y0, y1, x0, x1) of an (x0, y0, x1, y1) box lie within `margin_px` of the
    image border."""
    x0, y0, x1, y1 = box
    return np.array(
        [y0 < margin_px, y1 > lens.height - margin_px, x0 < margin_px, x1 > lens.width - margin_px]
    )


def cut_names(cut: np.ndarray) -> tuple[str, ...]:
    """The image borders that cut a box, by name."""
    return tuple(name for name, hidden in zip(EDGE_NAMES, cut, strict=True) if hidden)


def completed_box(
    box: np.ndarray,
    cut: np.ndarray,
    sides: tuple[int, int],
    width_px: tuple[float, float],
    edge_sigma_px: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The box with its hidden side edge moved out to where an object `width_px` (nominal,
    1-sigma) wide ends, and each coordinate's 1-sigma (px): `edge_sigma_px` for a visible edge,
    the width's for a completed one. `sides` are the two edges (in edge order) across the view.

    One side hidden: the object's far edge is `width_px` from its visible one (never nearer than
    the border). Both hidden (an object wider than the image): the visible centre stays, each
    edge uncertain by half the width."""
    box = box.astype(float).copy()
    sigmas = np.full(4, edge_sigma_px)
    low, high = (EDGE_COORD[i] for i in sides)  # x0/x1, or y0/y1 in a rolled image
    hidden = cut[list(sides)]
    width, sigma = width_px
    if hidden.all():
        sigmas[[low, high]] = width / 2
    elif hidden[0]:
        box[low] = min(box[low], box[high] - width)
        sigmas[low] = sigma
    elif hidden[1]:
        box[high] = max(box[high], box[low] + width)
        sigmas[high] = sigma
    return box, sigmas
