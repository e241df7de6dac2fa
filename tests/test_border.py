"""Boxes cut by the image border: which edges are hidden, and the box completed across a side."""

from __future__ import annotations

import numpy as np

from spotgrasp.geometry import Intrinsics
from spotgrasp.perception.localisation.border import completed_box, cut_edges, cut_names

LENS = Intrinsics.centred(512, 288, 500.0)


def test_only_edges_at_the_border_are_cut():
    cut = cut_edges(np.array([100.0, 0.5, 511.0, 200.0]), LENS, 2.0)
    assert cut_names(cut) == ("top", "right")
    assert not cut_edges(np.array([3.0, 3.0, 509.0, 285.0]), LENS, 2.0).any()


def test_a_hidden_side_moves_out_to_the_nominal_width():
    box = np.array([490.0, 50.0, 512.0, 120.0])
    cut = cut_edges(box, LENS, 2.0)
    completed, sigmas = completed_box(box, cut, (2, 3), (60.0, 6.0), 2.0)
    assert np.allclose(completed, [490.0, 50.0, 550.0, 120.0])
    assert np.allclose(sigmas, [2.0, 2.0, 6.0, 2.0])


def test_a_side_wider_than_the_nominal_stays_where_the_border_cuts_it():
    box = np.array([400.0, 50.0, 512.0, 120.0])
    completed, sigmas = completed_box(box, cut_edges(box, LENS, 2.0), (2, 3), (60.0, 6.0), 2.0)
    assert np.allclose(completed, box) and sigmas[2] == 6.0


def test_an_object_wider_than_the_image_keeps_its_visible_centre():
    box = np.array([0.0, 50.0, 512.0, 120.0])
    completed, sigmas = completed_box(box, cut_edges(box, LENS, 2.0), (2, 3), (800.0, 80.0), 2.0)
    assert np.allclose(completed, box) and np.allclose(sigmas[[0, 2]], 400.0)
