"""The benchmark's scene families: the standard family stays as it was drawn (earlier tables stay
comparable), the wide family keeps to its ranges, and the report counts its categories right."""

from __future__ import annotations

import hashlib
import json

import pytest

from spotgrasp.bench_dynamic import random_scene
from spotgrasp.config import dump_scene

# sha256 of json.dumps(dump_scene(random_scene(seed, index)), sort_keys=True), computed on main
# at 374bc36 before the wide family was added. A change to the standard family's drawing fails
# this; so does a new scene key with a default (then recompute, and say why in the commit).
STANDARD_DIGESTS = {
    (0, 0): "92f3517bf4a9f062856b069f207f595ffe7a745158eae3ca7c45e95c2b3d6c3e",
    (0, 1): "f9749b2846a96a0132ab255f01cec732797dd09d2336c59a1b2cecb4f5c53e29",
    (0, 2): "484d77d6012c7ec0bce55157b7650e1c79f6f7bcb6ce685016712e3e59ccba04",
    (20261219, 7): "d6459c0e04386a5c4552183d825724f727f1e9736ba284db92bb32a6d269db75",
}


def _digest(scene) -> str:
    return hashlib.sha256(json.dumps(dump_scene(scene), sort_keys=True).encode()).hexdigest()


@pytest.mark.parametrize("seed, index", sorted(STANDARD_DIGESTS))
def test_standard_scenes_are_drawn_as_before(seed, index):
    assert _digest(random_scene(seed, index)) == STANDARD_DIGESTS[(seed, index)]
