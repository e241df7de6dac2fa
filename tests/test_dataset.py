"""Synthetic VOC datasets: layout, boxes against the instance masks, determinism, upright Spot."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
import torch

from spotgrasp.config import ConfigError
from spotgrasp.executors import ExecutorConfig
from spotgrasp.perception.datasets.data import (
    CLASSES,
    PROFILES,
    SPLITS,
    TARGET_CLASS,
    VocAnnotation,
    VocObject,
    read_annotation,
    read_split,
    write_annotation,
)
from spotgrasp.perception.datasets.photos import ReservedPhotos, dhash
from spotgrasp.perception.datasets.synth import GENERATION_LOG, generate_dataset
from spotgrasp.perception.datasets.synth_looks import UNSEEN_FLOORS
from spotgrasp.perception.datasets.voc_dataset import VocDetection

BOX_TOLERANCE_PX = 1.5  # boxes are measured at full resolution, masks stored at input size


@pytest.fixture(scope="module")
def wrist_dataset(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("voc") / "wrist"
    calls = []
    generate_dataset(out, "wrist", 10, seed=3, progress=lambda i, n: calls.append((i, n)))
    assert calls[-1] == (10, 10)
    return out


def test_layout_is_valid_voc(wrist_dataset: Path) -> None:
    splits = {split: read_split(wrist_dataset, split) for split in SPLITS}
    ids = sorted(p.stem for p in (wrist_dataset / "JPEGImages").glob("*.jpg"))
    assert len(ids) == 10
    assert sorted(sum(splits.values(), [])) == ids, "the splits partition the images"
    width, height = PROFILES["wrist"].input_size
    for image_id in ids:
        image = cv2.imread(str(wrist_dataset / "JPEGImages" / f"{image_id}.jpg"))
        ann = read_annotation(wrist_dataset / "Annotations" / f"{image_id}.xml")
        assert image.shape == (height, width, 3) == (ann.height, ann.width, ann.depth)
        assert (wrist_dataset / "SegmentationObject" / f"{image_id}.png").is_file()
        for obj in ann.objects:
            assert obj.name in CLASSES
            x0, y0, x1, y1 = obj.box
            assert 0 <= x0 < x1 <= width and 0 <= y0 < y1 <= height
            assert obj.distance is not None and 0.2 < obj.distance < 9.0


def test_boxes_match_the_masks(wrist_dataset: Path) -> None:
    checked = 0
    for xml in sorted((wrist_dataset / "Annotations").glob("*.xml")):
        ann = read_annotation(xml)
        mask = cv2.imread(str(wrist_dataset / "SegmentationObject" / f"{ann.image_id}.png"), 0)
        for index, obj in enumerate(ann.objects, start=1):
            ys, xs = np.nonzero(mask == index)
            if len(xs) < 4:  # a sliver that vanished when the mask was resized
                continue
            from_mask = np.array([xs.min(), ys.min(), xs.max() + 1, ys.max() + 1])
            assert np.abs(from_mask - np.array(obj.box)).max() <= BOX_TOLERANCE_PX, obj
            checked += 1
        assert mask.max() <= len(ann.objects)
    assert checked >= 5, "the dataset should hold several labelled objects"


class CutOff(Exception):
    """The generation is stopped part way, as a Ctrl-C or a lost machine would."""


def dataset_files(root: Path) -> dict[str, bytes]:
    """Every image, mask, annotation and split file (not the run's log or timing)."""
    return {
        str(path.relative_to(root)): path.read_bytes()
        for path in sorted(root.rglob("*"))
        if path.is_file() and path.name not in ("dataset.json", GENERATION_LOG)
    }


def test_same_seed_same_dataset_on_any_executor_and_when_resumed(tmp_path, ray_cluster) -> None:
    """Two scenes (4 + 2 views): rendered in one worker, on Ray, and cut off after the first
    scene then resumed, the files are the same, byte for byte."""
    tiny = {"seed": 9, "size": (96, 128)}
    generate_dataset(tmp_path / "one", "spot", 6, **tiny, executor=ExecutorConfig(workers=1))
    generate_dataset(tmp_path / "ray", "spot", 6, **tiny, executor=ExecutorConfig("ray"))

    def stop_after_a_scene(done: int, total: int) -> None:
        if done == 4:
            raise CutOff

    with pytest.raises(CutOff):
        generate_dataset(tmp_path / "cut", "spot", 6, **tiny, progress=stop_after_a_scene)
    assert not (tmp_path / "cut" / "dataset.json").exists()
    calls = []
    summary = generate_dataset(
        tmp_path / "cut", "spot", 6, **tiny, progress=lambda *call: calls.append(call)
    )
    assert calls == [(4, 6), (6, 6)] and summary["images"] == 6
    one = dataset_files(tmp_path / "one")
    assert len(one) == 3 * 6 + len(SPLITS)
    assert dataset_files(tmp_path / "ray") == one
    assert dataset_files(tmp_path / "cut") == one


def test_splits_of_several_datasets_join(wrist_dataset: Path) -> None:
    sample = Path(__file__).resolve().parents[1] / "datasets" / "sample_wrist"
    first, second = VocDetection(wrist_dataset, "train"), VocDetection(sample, "train")
    both = VocDetection((wrist_dataset, sample), "train")
    assert len(both) == len(first) + len(second)
    image, target = both[len(first)]
    assert torch.equal(image, second[0][0])
    assert torch.equal(target["boxes"], second[0][1]["boxes"])


def test_cluttered_scenes_hold_more_catalogue_objects(tmp_path: Path) -> None:
    per_image = {}
    for mix in ("standard", "cluttered"):
        summary = generate_dataset(tmp_path / mix, "spot", 8, seed=5, mix=mix)
        assert summary["mix"] == mix
        distractors = sum(n for name, n in summary["instances"].items() if name != TARGET_CLASS)
        per_image[mix] = distractors / summary["images"]
    assert per_image["cluttered"] >= 2.0, per_image
    assert per_image["cluttered"] > per_image["standard"], per_image


def test_far_scenes_hold_far_bears_only(tmp_path: Path) -> None:
    generate_dataset(tmp_path, "wrist", 8, seed=5, mix="far")
    bears = [
        obj.distance
        for xml in (tmp_path / "Annotations").glob("*.xml")
        for obj in read_annotation(xml).objects
        if obj.name == TARGET_CLASS
    ]
    assert bears and min(bears) >= 3.3, bears


def test_unseen_looks_paint_an_unseen_floor(tmp_path: Path) -> None:
    """Under `looks="unseen"` the floor in view (the image's bottom fifth, less the objects)
    has the hue of one of UNSEEN_FLOORS in every image (the light scales, not tints, it)."""
    summary = generate_dataset(tmp_path, "wrist", 8, seed=5, looks="unseen")
    assert summary["looks"] == "unseen"
    hues = np.array([c["color"] for c in UNSEEN_FLOORS.values()])
    hues /= hues.sum(axis=1, keepdims=True)
    for path in (tmp_path / "JPEGImages").glob("*.jpg"):
        image = cv2.imread(str(path))[:, :, ::-1].astype(float)
        mask = cv2.imread(str(tmp_path / "SegmentationObject" / f"{path.stem}.png"), -1)
        bottom = image.shape[0] * 4 // 5
        floor = np.median(image[bottom:][mask[bottom:] == 0], axis=0)
        assert np.abs(hues - floor / floor.sum()).sum(axis=1).min() < 0.12, (path.stem, floor)


def test_backgrounds_put_the_objects_on_the_photos(tmp_path: Path) -> None:
    """With --backgrounds, most views show a photo where the floor was: here a green one, so
    the pixels outside every object mask are green in those views; a reserved photo in the
    folder is left out."""
    photos = tmp_path / "photos"
    photos.mkdir()
    rng = np.random.default_rng(0)
    green = np.zeros((480, 640, 3), np.uint8)
    green[..., 1] = rng.integers(150, 256, (480, 640))
    cv2.imwrite(str(photos / "green.jpg"), green)
    listed = cv2.resize(rng.integers(0, 256, (6, 8, 3), dtype=np.uint8), (640, 480))
    cv2.imwrite(str(photos / "listed.png"), listed)
    reserved = ReservedPhotos(frozenset(), (dhash(listed),))
    out = tmp_path / "voc"
    summary = generate_dataset(out, "wrist", 8, seed=5, backgrounds=photos, reserved=reserved)
    assert summary["backgrounds"] == {"folder": str(photos), "photos": 1}
    on_photo = 0
    for path in (out / "JPEGImages").glob("*.jpg"):
        image = cv2.imread(str(path)).astype(float)  # BGR
        mask = cv2.imread(str(out / "SegmentationObject" / f"{path.stem}.png"), -1)
        blue, green_, red_ = np.median(image[mask == 0], axis=0)
        if green_ > 2 * max(blue, red_):
            on_photo += 1
    assert 2 <= on_photo <= 7  # P_PHOTO of 8 views, the rest on simulated floors


def test_spot_images_are_grayscale_portrait(tmp_path: Path) -> None:
    generate_dataset(tmp_path, "spot", 2, seed=4)
    width, height = PROFILES["spot"].input_size
    assert height > width, "Spot's 640 x 480 raw image turned upright is portrait"
    for path in (tmp_path / "JPEGImages").glob("*.jpg"):
        assert cv2.imread(str(path), cv2.IMREAD_UNCHANGED).shape == (height, width)


def test_size_overrides_the_profile(tmp_path: Path) -> None:
    summary = generate_dataset(tmp_path, "spot", 2, seed=4, size=(240, 320))
    assert summary["input_size"] == [240, 320]
    for path in (tmp_path / "JPEGImages").glob("*.jpg"):
        assert cv2.imread(str(path), cv2.IMREAD_UNCHANGED).shape == (320, 240)
        ann = read_annotation(tmp_path / "Annotations" / f"{path.stem}.xml")
        assert (ann.width, ann.height) == (240, 320)
        assert all(0 <= o.box[0] < o.box[2] <= 240 for o in ann.objects)


def test_annotation_round_trip(tmp_path: Path) -> None:
    ann = VocAnnotation(
        "x", 64, 48, 3, (VocObject("duck", (2.0, 3.0, 20.0, 30.0), True, False, 1.25),), "wrist"
    )
    write_annotation(tmp_path / "x.xml", ann)
    assert read_annotation(tmp_path / "x.xml") == ann


def test_bad_dataset_is_a_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="not a VOC dataset"):
        VocDetection(tmp_path, "train")
    (tmp_path / "bad.xml").write_text("<annotation><size>")
    with pytest.raises(ConfigError, match="not a readable VOC annotation"):
        read_annotation(tmp_path / "bad.xml")
