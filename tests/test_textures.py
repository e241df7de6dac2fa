"""Both renderers draw the textures the scene says, whenever they are set: pybullet's EGL plugin
drew a texture set on a loaded body as another image, or on another body (sim/textures.py), so
every dataset it rendered had one floor look."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

import spotgrasp
from spotgrasp.config import LightConfig
from spotgrasp.sim import randomise
from spotgrasp.sim.cameras import CAMERAS
from spotgrasp.sim.textures import textured_urdf
from spotgrasp.sim.world import World

RED, GREEN, BLUE = (220, 40, 40), (40, 220, 40), (40, 40, 220)
LENS = CAMERAS["wrist"].image.scaled(0.125)  # 160 x 90: enough floor and cube, fast
CUBE_AT = (3.0, 0.0, 0.2)  # in the wrist camera's view in the look pose
CUBE_SCALE = 0.4  # cube.urdf's 1 m cube, to 0.4 m
AWAY = [{"name": "bear", "class": "teddy_bear", "x": -3.0, "y": 0.0}]  # behind Spot


def image_of(folder: Path, rgb: tuple[int, int, int]) -> Path:
    """A small PNG of one colour."""
    path = folder / f"{'_'.join(map(str, rgb))}.png"
    cv2.imwrite(str(path), np.full((16, 16, 3), rgb[::-1], dtype=np.uint8))
    return path


def colour_of(world: World, body: int) -> np.ndarray:
    """The wrist image's pixels that show `body`, rendered now (N x 3, RGB)."""
    image, seg = randomise.render_labelled(world, "wrist", LightConfig(), lens=LENS)
    pixels = image[seg == body].astype(float)
    assert len(pixels) > 50, "the body is in view"
    return pixels


def assert_looks(pixels: np.ndarray, rgb: tuple[int, int, int]) -> None:
    """The pixels take the image's colour: its strongest channel leads the others by half."""
    mean = pixels.mean(axis=0)
    strongest = int(np.argmax(rgb))
    others = np.delete(mean, strongest)
    assert mean[strongest] > 1.5 * others.max(), f"mean RGB {mean.round()} should look like {rgb}"


def test_a_floor_texture_set_after_renders_is_drawn(open_world, tmp_path):
    world = open_world(AWAY)
    colour_of(world, world.floor)  # the scene's floor, checker_blue.png, is drawn first
    for rgb in (RED, GREEN):
        randomise.paint_floor(world, texture=image_of(tmp_path, rgb), rgb=(1.0, 1.0, 1.0))
        assert_looks(colour_of(world, world.floor), rgb)
    randomise.paint_floor(world, texture=None, rgb=(0.2, 0.2, 0.9))
    plain = colour_of(world, world.floor)
    assert_looks(plain, BLUE)
    assert plain.std(axis=0).max() < 10.0, "plain: no checker left on it"


def test_a_texture_set_on_an_object_after_renders_is_drawn(open_world, tmp_path):
    world = open_world(AWAY)
    client = world.sim.client
    cube = client.loadURDF(str(textured_urdf("cube.urdf", None)), CUBE_AT, globalScaling=CUBE_SCALE)
    colour_of(world, cube)
    floor = colour_of(world, world.floor).mean(axis=0)
    for rgb in (RED, GREEN):
        client.removeBody(cube)
        urdf = textured_urdf("cube.urdf", image_of(tmp_path, rgb))
        cube = client.loadURDF(str(urdf), CUBE_AT, globalScaling=CUBE_SCALE)
        assert_looks(colour_of(world, cube), rgb)
    np.testing.assert_allclose(colour_of(world, world.floor).mean(axis=0), floor, atol=1.0)


def test_a_second_world_draws_its_own_floor_texture(open_world, tmp_path):
    for rgb in (RED, GREEN):
        world = open_world(
            AWAY, floor={"texture": str(image_of(tmp_path, rgb)), "color": (1, 1, 1)}
        )
        assert_looks(colour_of(world, world.floor), rgb)
        world.close()


def test_no_module_sets_a_texture_on_a_loaded_body():
    """EGL draws such a texture on another image or body (sim/textures.py): a body gets its
    texture when it is loaded, from `textured_urdf`."""
    package = Path(spotgrasp.__file__).parent
    offenders = [p.name for p in package.rglob("*.py") if ".loadTexture(" in p.read_text()]
    assert not offenders, f"{offenders} load textures for changeVisualShape"
