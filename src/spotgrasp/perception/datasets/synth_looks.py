"""How a synthetic detector scene looks (synth_scene.py draws where things are): the bear's fur,
tint and shape, the floor, the light, the camera's sensor effects, and the floor textures every
dataset draws from. Each draw takes the generator it is handed, in the datasets' draw order.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import cv2
import numpy as np
import pybullet_data

from spotgrasp.config import LightConfig
from spotgrasp.sim import randomise
from spotgrasp.sim.world import World

# Bears of many looks (issue 34): in P_DRESSED_BEAR of scenes the bear wears one of the dataset's
# FUR_TEXTURES furs, a tint and a shape (sim/randomise.py); the rest keep the catalogue's, which
# the simulator's own scenes show. Their draws come from a stream of their own (BEAR_LOOKS
# with the seed), so the rest of every scene is drawn as without them; the furs are few, since
# pybullet keeps each textured mesh it loads for as long as the process lives.
P_DRESSED_BEAR = 0.8
FUR_TEXTURES = 48
BEAR_LOOKS = 1 << 21
# photometric sensor effects at the stored resolution
NOISE_SIGMA_MAX = 5.0  # grey levels
P_BLUR, P_MOTION_BLUR = 0.3, 0.15
PROCEDURAL_TEXTURES = 24
DATA_TEXTURES = ("checker_blue.png", "checker_grid.jpg", "tex256.png", "uvmap.png", "colors16.png")
# the floors and lights every detector was trained on (the wide benchmark family draws others):
# a texture (DATA_TEXTURES or a procedural one) in P_TEXTURED_FLOOR of scenes, else plain, tinted
# FLOOR_TINT per channel; one light a view, direction (x, y in LIGHT_XY, z in LIGHT_Z), no shadows
P_TEXTURED_FLOOR = 0.85
FLOOR_TINT = (0.35, 1.0)
LIGHT_XY = (-1.0, 1.0)
LIGHT_Z = (0.2, 1.0)
LIGHT_AMBIENT = (0.3, 0.8)
LIGHT_DIFFUSE = (0.2, 0.8)
LIGHT_SPECULAR = (0.0, 0.4)
# Floors and lights outside those training sets (the wide benchmark family's, and `dataset
# generate --looks unseen`'s). The shipped detectors' datasets were rendered by EGL before
# sim/textures.py, when it drew no floor texture but the plane's own checker and, as it still
# does, ignores the light's ambient, diffuse and specular settings (sim/egl_shadows.py: it also
# drew a faint shadow map then), so their floors were the plane's checker tinted 0.35-1.0 per
# channel and their lights differed only in direction, from 8 deg or more above the horizon.
# Each floor here is that checker (PLANE_CHECKER, the wide family's default floor) with a channel
# below that tint; each light comes from nearer the horizon (and is dimmer or brighter than any
# training light, for the TinyRenderer, which draws those settings).
PLANE_CHECKER = "checker_blue.png"  # plane.urdf's own texture, in pybullet_data
UNSEEN_FLOORS: dict[str, dict] = {
    "dark": {"color": (0.15, 0.15, 0.17)},
    "brown": {"color": (0.55, 0.33, 0.18)},  # near the bear's own colour
    "green": {"color": (0.25, 0.55, 0.25)},
    "blue": {"color": (0.2, 0.3, 0.7)},
}
UNSEEN_LIGHTS: dict[str, dict] = {
    "low_ahead": {"direction": (1.0, 0.0, 0.1), "ambient": 0.2, "diffuse": 0.7},
    "low_side": {"direction": (0.2, 1.0, 0.1), "ambient": 0.2, "diffuse": 0.7},
    "low_behind": {"direction": (-1.0, -0.3, 0.12), "ambient": 0.9, "diffuse": 0.5},
    "grazing": {"direction": (0.6, -1.0, 0.05), "ambient": 0.9, "diffuse": 0.5},
}


# the floors and lights drawn: the training ranges, or UNSEEN_FLOORS and UNSEEN_LIGHTS
Looks = Literal["training", "unseen"]


def dress_bear(world: World, name: str, seed: int, scene_index: int, folder: Path) -> None:
    """In P_DRESSED_BEAR of scenes, make the bear anew in a fur (its image written to `folder`),
    tint and shape from the dataset's own."""
    rng = np.random.default_rng([seed, scene_index, BEAR_LOOKS])
    if rng.random() >= P_DRESSED_BEAR:
        return
    fur = randomise.fur_image(
        np.random.default_rng([seed, BEAR_LOOKS, int(rng.integers(FUR_TEXTURES))])
    )
    path = folder / "fur.png"
    cv2.imwrite(str(path), cv2.cvtColor(fur, cv2.COLOR_RGB2BGR))
    randomise.restyle(world, name, randomise.bear_looks(rng, path))


def _paint_training_floor(world: World, textures, folder: Path, rng: np.random.Generator) -> None:
    """A floor from the training ranges: a texture (written to `folder`) or plain, tinted."""
    textured = rng.random() < P_TEXTURED_FLOOR  # drawn first: the datasets' draw order
    texture = textures[int(rng.integers(len(textures)))] if textured else None
    if texture is not None:
        name, data = texture
        (folder / name).write_bytes(data)
    randomise.paint_floor(
        world,
        texture=None if texture is None else folder / texture[0],
        rgb=tuple(rng.uniform(*FLOOR_TINT, 3)),
    )


def _training_light(rng: np.random.Generator) -> LightConfig:
    return LightConfig(
        direction=(*rng.uniform(*LIGHT_XY, 2), float(rng.uniform(*LIGHT_Z))),
        ambient=float(rng.uniform(*LIGHT_AMBIENT)),
        diffuse=float(rng.uniform(*LIGHT_DIFFUSE)),
        specular=float(rng.uniform(*LIGHT_SPECULAR)),
    )


def paint_floor(
    world: World, looks: Looks, textures, folder: Path, rng: np.random.Generator
) -> None:
    """A floor from the training ranges (its texture written to `folder`), or an unseen one."""
    if looks == "unseen":
        checker = Path(pybullet_data.getDataPath()) / PLANE_CHECKER
        randomise.paint_floor(world, texture=checker, rgb=_pick(UNSEEN_FLOORS, rng)["color"])
    else:
        _paint_training_floor(world, textures, folder, rng)


def light(looks: Looks, rng: np.random.Generator) -> LightConfig:
    """A view's light: from the training ranges, or an unseen one."""
    return LightConfig(**_pick(UNSEEN_LIGHTS, rng)) if looks == "unseen" else _training_light(rng)


def _pick(looks: dict[str, dict], rng: np.random.Generator) -> dict:
    return looks[list(looks)[int(rng.integers(len(looks)))]]


def sensor_effects(image: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Gaussian read noise, defocus or motion blur."""
    out = image.astype(np.float32)
    if rng.random() < P_BLUR:
        out = cv2.GaussianBlur(out, (0, 0), float(rng.uniform(0.5, 1.2)))
    elif rng.random() < P_MOTION_BLUR:
        length = int(rng.integers(3, 8))
        kernel = np.zeros((length, length), np.float32)
        kernel[length // 2, :] = 1.0 / length
        rot = cv2.getRotationMatrix2D((length / 2 - 0.5, length / 2 - 0.5), rng.uniform(0, 180), 1)
        kernel = cv2.warpAffine(kernel, rot, (length, length))
        out = cv2.filter2D(out, -1, kernel / max(kernel.sum(), 1e-6))
    out += rng.normal(0.0, rng.uniform(0.0, NOISE_SIGMA_MAX), out.shape).astype(np.float32)
    return np.clip(out, 0, 255).astype(np.uint8)


def make_textures(seed: int) -> tuple[tuple[str, bytes], ...]:
    """pybullet_data's images plus procedural floor textures (checkers, stripes, noise, tiles),
    as (file name, PNG or JPEG contents)."""
    rng = np.random.default_rng([seed, 1 << 20])
    size = 256
    data = Path(pybullet_data.getDataPath())
    textures = [(name, (data / name).read_bytes()) for name in DATA_TEXTURES]
    yy, xx = np.mgrid[0:size, 0:size]
    for i in range(PROCEDURAL_TEXTURES):
        a, b = rng.uniform(0, 255, 3), rng.uniform(0, 255, 3)
        kind = i % 4
        period = int(rng.integers(8, 64))
        if kind == 0:
            t = ((xx // period + yy // period) % 2).astype(float)
        elif kind == 1:
            t = ((xx * np.cos(i) + yy * np.sin(i)) // period % 2).astype(float)
        elif kind == 2:
            coarse = rng.random((size // period + 1, size // period + 1))
            t = cv2.resize(coarse, (size, size), interpolation=cv2.INTER_CUBIC)
        else:
            t = (((xx % period) < 2) | ((yy % period) < 2)).astype(float)
        t = np.clip(t + rng.normal(0, 0.08, t.shape), 0, 1)[..., None]
        image = (a * (1 - t) + b * t).astype(np.uint8)
        textures.append((f"texture_{i:02d}.png", cv2.imencode(".png", image)[1].tobytes()))
    return tuple(textures)
