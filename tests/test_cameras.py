"""Every camera against the scene it renders: projections land in segmentation masks, and depth
agrees with an independent ray cast through the same pixel."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from egl_reload_probe import NOT_AVAILABLE
from spotgrasp.perception.datasets.data import PROFILES, profile_of
from spotgrasp.sim.cameras import CAMERAS, DepthNoise
from spotgrasp.sim.egl_shadows import ShadowSwitch
from spotgrasp.sim.world import World

# Where each camera sees a bear: the wrist camera in the look pose sees 1.5-5 m ahead; Spot's
# front-left camera looks 33 deg right and 20 deg down (FACTS §2), the front-right one mirrors it.
VIEWS = {
    "wrist": (3.0, 0.2),
    "spot_left": (1.5, -0.6),
    "spot_right": (1.5, 0.6),
}


def pixel_of(point_world, pose, lens) -> tuple[int, int]:
    u, v = lens.project(pose.inverse().apply(point_world))[0]
    assert 0 <= u < lens.width and 0 <= v < lens.height, "the object must be in view"
    return int(u), int(v)


def ray_cast_depth(world: World, pose, lens, pixel) -> float:
    """Depth along the optical axis of the first surface through a pixel centre (rayTest)."""
    ray = lens.rays(np.array([[pixel[0] + 0.5, pixel[1] + 0.5]]))[0]
    far = pose.apply(ray * 10.0)
    hit = world.sim.client.rayTest(pose.position.tolist(), far.tolist())[0]
    return float(hit[2] * 10.0)


@pytest.fixture(scope="module", params=sorted(VIEWS))
def shot(request, make_scene):
    camera = request.param
    x, y = VIEWS[camera]
    with World(make_scene([{"name": "bear", "class": "teddy_bear", "x": x, "y": y}])) as world:
        yield camera, world, world.capture(camera, segmentation=True)


def test_object_centre_projects_into_its_segmentation_mask(shot):
    camera, world, frame = shot
    bear = world.objects["bear"]
    centre = world.object_pose("bear").position
    u, v = pixel_of(centre, frame.image_pose, frame.image_intrinsics)
    assert frame.image_segmentation[v, u] == bear
    # and the mask is a compact blob around it, not a stray pixel
    assert np.count_nonzero(frame.image_segmentation == bear) > 100


def test_depth_equals_ray_cast_depth(shot):
    camera, world, frame = shot
    centre = world.object_pose("bear").position
    u, v = pixel_of(centre, frame.depth_pose, frame.depth_intrinsics)
    assert frame.depth_segmentation[v, u] == world.objects["bear"]
    expected = ray_cast_depth(world, frame.depth_pose, frame.depth_intrinsics, (u, v))
    # the ray test hits the bear's collision hulls, which Bullet pads by a few millimetres
    assert frame.depth_mm[v, u] / 1000.0 == pytest.approx(expected, abs=0.004)


def test_image_formats_as_delivered(shot):
    camera, _, frame = shot
    spec = CAMERAS[camera]
    width, height = spec.read_size
    expected = (height, width) + (() if spec.grayscale else (3,))
    assert frame.image.shape == expected and frame.image.dtype == np.uint8
    lens = frame.image_intrinsics
    assert (lens.width, lens.height) == (width, height)
    assert frame.depth_mm.shape == (spec.depth.height, spec.depth.width)
    assert frame.depth_mm.dtype == np.uint16


def test_each_camera_renders_at_the_size_its_detector_reads():
    for camera, spec in CAMERAS.items():
        profile = PROFILES[profile_of(camera)]
        width, height = profile.input_size
        upright = (width, height) if profile.upright is None else (height, width)
        assert spec.read_size == upright, camera


def test_a_smaller_render_shows_what_the_sensor_shows(make_scene):
    """The wrist image rendered at its detector's size is the sensor's image shrunk (area
    filter), pixel for pixel within a grey level on average: the same lens, fewer pixels. A
    zoomed frame (a search) is twice the size; `images: sensor` gives the sensor's own."""
    bear = [{"name": "bear", "class": "teddy_bear", "x": 3.0, "y": 0.2}]
    with World(make_scene(bear, cameras={"images": "sensor"})) as world:
        full = world.capture("wrist")
    with World(make_scene(bear)) as world:
        small, zoomed = world.capture("wrist"), world.capture("wrist", zoom=2.0)
    sensor = CAMERAS["wrist"].image
    assert full.image.shape[:2] == (sensor.height, sensor.width)
    assert zoomed.image.shape[:2] == (2 * small.image.shape[0], 2 * small.image.shape[1])
    width, height = small.image.shape[1], small.image.shape[0]
    shrunk = cv2.resize(full.image, (width, height), interpolation=cv2.INTER_AREA)
    difference = np.abs(shrunk.astype(float) - small.image)
    assert difference.mean() < 1.0
    assert np.percentile(difference, 99) < 25.0  # edges alias a little, nothing moves
    assert np.array_equal(full.depth_mm, small.depth_mm)


def test_realistic_depth_noise_grows_with_range_squared(make_scene):
    """Over a flat floor, the error spread at each range matches sigma = k z^2 within 25%."""
    noise = DepthNoise()  # what `depth: realistic` uses
    with World(make_scene(depth="none")) as world:
        clean = world.capture("wrist")
    with World(make_scene(depth="realistic")) as world:
        noisy = world.capture("wrist")
    truth = clean.depth_mm / 1000.0
    measured = noisy.depth_mm / 1000.0
    valid = (truth > 0) & (measured > 0)
    for low, high in [(1.4, 1.8), (2.5, 3.0), (3.4, 3.9)]:
        band = valid & (truth >= low) & (truth < high)
        assert band.sum() > 500
        error = measured[band] - truth[band]
        expected = noise.rel_sq * np.mean(truth[band] ** 2)
        assert np.std(error) == pytest.approx(expected, rel=0.25)
    assert np.mean(noisy.depth_mm == 0) > np.mean(clean.depth_mm == 0), "noise makes holes"


def test_no_depth_beyond_range(make_scene):
    with World(make_scene()) as world:
        frame = world.capture("wrist")
    low, high = CAMERAS["wrist"].depth_range
    valid = frame.depth_mm[frame.depth_mm > 0] / 1000.0
    assert valid.min() >= low and valid.max() <= high
    assert np.mean(frame.depth_mm == 0) > 0.05, "the far floor lies beyond 4 m: no depth there"


@pytest.mark.parametrize("renderer", ["egl", "tiny"])
def test_a_box_casts_a_shadow_only_when_the_light_asks(make_scene, renderer):
    """Both renderers draw shadows exactly when the scene's light asks: EGL through its own
    switch, which pybullet does not expose (sim/egl_shadows.py), so a shadowed render must not
    leave the next one shadowed."""
    box = [{"name": "bear", "class": "box", "x": 2.5, "y": 0.0}]

    def wrist_image(shadows: bool) -> np.ndarray:
        scene = make_scene(
            box,
            sim={"renderer": renderer},
            light={"direction": (-0.6, 0.8, 0.5), "shadows": shadows},
        )
        with World(scene) as world:
            if world.sim.renderer != renderer:
                pytest.skip(f"the {renderer} renderer is not available here")
            return world.capture("wrist").image.astype(float)

    plain, shadowed, plain_again = wrist_image(False), wrist_image(True), wrist_image(False)
    darkened = (plain - shadowed).mean(axis=2)  # grey levels; EGL's shadows are faint (<= 10)
    assert np.count_nonzero(darkened > 4.0) > 50, "the box's shadow on the floor"
    assert np.count_nonzero(darkened < -4.0) < np.count_nonzero(darkened > 4.0) / 2
    assert np.array_equal(plain, plain_again)


def test_a_plugin_without_the_shadow_switch_is_left_drawing_shadow_maps(tmp_path, caplog):
    """Another pybullet build may not have the flag: renders stay correct, and it is said."""
    plugin = tmp_path / "eglRenderer.so"
    plugin.write_bytes(b"\x7fELF\x02\x01" + bytes(64))
    assert ShadowSwitch.find(str(plugin)) is None
    assert "every render draws a shadow map" in caplog.text


def test_a_world_opened_after_the_plugin_moved_still_renders_without_shadows():
    """pybullet unloads the EGL plugin when its last world closes (after every benchmark trial),
    and a later load may map it elsewhere: the shadow switch must be the new copy's. A switch
    kept from the first load left the shadow map on (4 590 values of the demo's wrist image)
    or wrote into unmapped memory (the test suite's segfault)."""
    probe = Path(__file__).with_name("egl_reload_probe.py")
    scene = Path(__file__).resolve().parents[1] / "configs" / "scene.yaml"
    run = subprocess.run(
        [sys.executable, str(probe), str(scene)], capture_output=True, text=True, timeout=300
    )
    if run.returncode == NOT_AVAILABLE:
        pytest.skip(run.stdout.strip().splitlines()[-1])
    assert run.returncode == 0, run.stderr[-2000:]
