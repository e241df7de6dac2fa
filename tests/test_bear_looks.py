"""Bears of many looks in synthetic datasets (issue 34): the simulated bear was one mesh in one
flat brown, and detectors trained on it missed real plush bears of other colours and shapes."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pybullet_data
import pytest

from spotgrasp.config import LightConfig
from spotgrasp.perception.datasets.data import TARGET_CLASS, read_annotation
from spotgrasp.perception.datasets.synth import generate_dataset
from spotgrasp.sim import randomise
from spotgrasp.sim.cameras import CAMERAS
from spotgrasp.sim.objects import CATALOGUE, Looks
from spotgrasp.sim.textures import textured_mesh
from spotgrasp.sim.world import World

LENS = CAMERAS["wrist"].image.scaled(0.25)  # 320 x 180: the bear at 2.2 m fills ~600 pixels
IN_VIEW = [{"name": "bear", "class": "teddy_bear", "x": 2.2, "y": 0.0}]
TEAL_FUR = 3  # fur_image's seed that draws a teal fur, far from the catalogue's brown
BOX_TOLERANCE_PX = 1.5  # as tests/test_dataset.py: boxes measured at full size, masks stored small
# EGL filters textures: its fur bear's neighbouring pixels differed 1.7x as much as a plain
# bear's in its colour (TinyRenderer's 2.8x)
FUR_ROUGHER = 1.3
AXIS_MM = 2.0  # an AABB side's error, mm: the collision margin does not stretch


def chroma(rgb: np.ndarray) -> np.ndarray:
    """Colour without brightness: each channel's share of the sum."""
    rgb = np.asarray(rgb, float)
    return rgb / rgb.sum(axis=-1, keepdims=True)


def fur_file(folder: Path, seed: int) -> tuple[Path, np.ndarray]:
    """A fur image written to a PNG, and its mean colour (RGB)."""
    fur = randomise.fur_image(np.random.default_rng(seed))
    path = folder / f"fur_{seed}.png"
    cv2.imwrite(str(path), cv2.cvtColor(fur, cv2.COLOR_RGB2BGR))
    return path, fur.reshape(-1, 3).mean(axis=0)


def render_bear(world: World) -> tuple[np.ndarray, float]:
    """The wrist image's pixels that show the bear, rendered now (N x 3, RGB), and how rough
    it looks: the mean difference between neighbouring pixels on it."""
    image, seg = randomise.render_labelled(world, "wrist", LightConfig(), lens=LENS)
    bear = seg == world.objects["bear"]
    assert bear.sum() > 200, "the bear is in view"
    pairs = bear[:, 1:] & bear[:, :-1]
    steps = np.abs(image[:, 1:].astype(float) - image[:, :-1])[pairs]
    return image[bear].astype(float), float(steps.mean())


def test_a_fur_on_the_bear_is_drawn_in_its_colour(open_world, tmp_path):
    world = open_world(IN_VIEW)
    plain = render_bear(world)[0].mean(axis=0)
    fur, fur_rgb = fur_file(tmp_path, TEAL_FUR)
    assert np.abs(chroma(fur_rgb) - chroma(plain)).max() > 0.1, "the fur is unlike the plain bear"
    randomise.restyle(world, "bear", Looks(texture=fur, rgba=(1.0, 1.0, 1.0, 1.0)))
    dressed, rough = render_bear(world)
    error = np.abs(chroma(dressed.mean(axis=0)) - chroma(fur_rgb)).max()
    assert error < 0.04, (
        f"mean RGB {dressed.mean(axis=0).round()} should look like {fur_rgb.round()}"
    )
    randomise.restyle(world, "bear", Looks(rgba=(*(fur_rgb / 255.0), 1.0)))
    smooth = render_bear(world)[1]
    assert rough > FUR_ROUGHER * smooth, "the fur is rougher than a plain bear of its colour"


def test_the_textured_bear_mesh_has_texture_coordinates(tmp_path):
    obj = Path(pybullet_data.getDataPath()) / CATALOGUE[TARGET_CLASS].visual_mesh
    assert "\nvt " not in obj.read_text(), "the catalogue's mesh has none of its own"
    copy = textured_mesh(obj.name, fur_file(tmp_path, 0)[0]).read_text().splitlines()
    vertices = np.array([line.split()[1:4] for line in copy if line.startswith("v ")], float)
    uvs = np.array([line.split()[1:3] for line in copy if line.startswith("vt ")], float)
    assert len(uvs) == 3 * len(vertices) and uvs.min() >= 0.0 and uvs.max() <= 1.0
    low, extent = vertices.min(axis=0), (vertices.max(axis=0) - vertices.min(axis=0)).max()
    faces = [[word.split("/") for word in line.split()[1:]] for line in copy if line[:2] == "f "]
    assert faces and all(len(corner) == 2 for face in faces for corner in face)
    for face in faces[::50]:  # each corner takes its vertex's projection along one axis
        index = [int(v) - 1 for v, _ in face]
        uv = uvs[[int(t) - 1 for _, t in face]]
        kept = [a for a in range(3) if a != (int(face[0][1]) - 1) % 3]
        np.testing.assert_allclose(uv, (vertices[index] - low)[:, kept] / extent, atol=1e-4)


def test_a_mesh_with_texture_coordinates_keeps_its_own(tmp_path):
    obj = Path(pybullet_data.getDataPath()) / "cube.obj"
    own = [line for line in obj.read_text().splitlines() if line.startswith(("vt ", "f "))]
    copy = textured_mesh("cube.obj", fur_file(tmp_path, 0)[0]).read_text().splitlines()
    assert [line for line in copy if line.startswith(("vt ", "f "))] == own


def test_a_stretched_bear_is_stretched_and_rests_on_the_floor(make_scene):
    stretch = (1.12, 0.88, 1.05)
    with World(make_scene(IN_VIEW, sim={"renderer": "tiny"}), settle=False) as world:
        client = world.sim.client
        before = np.asarray(client.getAABB(world.objects["bear"]))
        after = np.asarray(client.getAABB(randomise.restyle(world, "bear", Looks(stretch=stretch))))
    np.testing.assert_allclose(
        np.ptp(after, axis=0), np.ptp(before, axis=0) * stretch, atol=AXIS_MM / 1000
    )
    np.testing.assert_allclose(after.mean(axis=0)[:2], before.mean(axis=0)[:2], atol=0.01)
    assert after[0, 2] == pytest.approx(before[0, 2], abs=1e-6), "it rests on the floor"


def test_a_scene_files_bear_keeps_the_catalogue_look(make_scene, tmp_path):
    with World(make_scene(IN_VIEW, sim={"renderer": "tiny"}), settle=False) as world:
        shape = world.sim.client.getVisualShapeData(world.objects["bear"])[0]
        assert Path(shape[4].decode()).name == CATALOGUE[TARGET_CLASS].visual_mesh
        assert shape[7] == pytest.approx(CATALOGUE[TARGET_CLASS].rgba)
        looks = randomise.bear_looks(np.random.default_rng(0), fur_file(tmp_path, 0)[0])
        dressed = randomise.restyle(world, "bear", looks)
        shape = world.sim.client.getVisualShapeData(dressed)[0]
        assert Path(shape[4].decode()).name != CATALOGUE[TARGET_CLASS].visual_mesh
        assert shape[7] == pytest.approx(looks.rgba)


def test_furs_come_in_many_colours():
    means = np.array(
        [randomise.fur_image(np.random.default_rng(s)).mean(axis=(0, 1)) for s in range(24)]
    )
    distinct = [means[0]]
    for mean in means[1:]:
        if min(np.abs(mean - other).max() for other in distinct) > 30:
            distinct.append(mean)
    assert len(distinct) >= 5, f"mean colours {means.round()}"
    again = randomise.fur_image(np.random.default_rng(7))
    assert np.array_equal(again, randomise.fur_image(np.random.default_rng(7))), "from the rng"


def test_a_dataset_of_dressed_bears_keeps_boxes_on_masks(tmp_path):
    generate_dataset(tmp_path, "wrist", 8, seed=5)
    catalogue = chroma(np.asarray(CATALOGUE[TARGET_CLASS].rgba[:3]))
    bear_chromas, checked = [], 0
    for xml in sorted((tmp_path / "Annotations").glob("*.xml")):
        ann = read_annotation(xml)
        mask = cv2.imread(str(tmp_path / "SegmentationObject" / f"{ann.image_id}.png"), 0)
        image = cv2.imread(str(tmp_path / "JPEGImages" / f"{ann.image_id}.jpg"))[..., ::-1]
        for index, obj in enumerate(ann.objects, start=1):
            ys, xs = np.nonzero(mask == index)
            if len(xs) < 4:  # a sliver that vanished when the mask was resized
                continue
            from_mask = np.array([xs.min(), ys.min(), xs.max() + 1, ys.max() + 1])
            error = from_mask - np.array(obj.box)
            holds = error[:2].min() >= -BOX_TOLERANCE_PX and error[2:].max() <= BOX_TOLERANCE_PX
            assert holds, f"{obj} should hold its mask's box {from_mask}"
            # at the border, a part thinner than a stored pixel may vanish from the small mask
            assert obj.truncated or np.abs(error).max() <= BOX_TOLERANCE_PX, obj
            checked += 1
            if obj.name == TARGET_CLASS and len(xs) > 50:
                bear_chromas.append(chroma(image[ys, xs].mean(axis=0)))
    assert checked >= 5 and bear_chromas, "the dataset shows bears and other objects"
    off = [np.abs(c - catalogue).max() for c in bear_chromas]
    assert max(off) > 0.07, "some bear is not the catalogue's brown"
