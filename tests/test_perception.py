"""Detector building blocks: VOC metrics, box mapping, anchors, augmentation, training steps."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch
from torch.utils.data import DataLoader

from spotgrasp.config import ConfigError
from spotgrasp.perception.datasets.data import PROFILES
from spotgrasp.perception.datasets.synth import generate_dataset
from spotgrasp.perception.datasets.voc_dataset import VocDetection, collate
from spotgrasp.perception.detection.detector import (
    Detector,
    ModelSpec,
    boxes_to_raw,
    build_model,
    load_model,
    resolve_weights,
    save_weights,
)
from spotgrasp.perception.detection.evaluate import benchmark_detector, write_detection_report
from spotgrasp.perception.detection.metrics import (
    SCORE_GRID,
    ClassAccumulator,
    ImageMatch,
    iou_matrix,
    match,
    voc_ap,
)
from spotgrasp.perception.detection.presets import train_transforms
from spotgrasp.perception.detection.train import CROP_SIZES, TrainConfig, train_detector
from spotgrasp.sim.world import World

SAMPLES = Path(__file__).resolve().parents[1] / "datasets"


def test_iou_and_ap_by_hand() -> None:
    assert iou_matrix([[0, 0, 2, 2]], [[1, 1, 3, 3]])[0, 0] == pytest.approx(1 / 7)
    # two positives; detections: hit, miss, hit -> precision 1, 1/2, 2/3 at recall 1/2, 1/2, 1
    assert voc_ap(np.array([0.5, 0.5, 1.0]), np.array([1.0, 0.5, 2 / 3])) == pytest.approx(
        0.5 * 1.0 + 0.5 * 2 / 3
    )


def test_operating_point_is_the_best_f_beta_threshold_by_hand() -> None:
    # three positives; detections at 0.9 hit, 0.6 miss, 0.4 hit, 0.2, 0.16 and 0.13 miss, 0.11
    # hit. F1 = 2 h / (3 + r) is best keeping those >= 0.25 to 0.4 (h 2, r 3: 4/6; >= 0.1: 6/10;
    # >= 0.65: 2/4). F2 = 5 h / (12 + r) weighs recall more: best at >= 0.1 (15/19, against 10/15)
    acc = ClassAccumulator()
    scores = np.array([0.9, 0.6, 0.4, 0.2, 0.16, 0.13, 0.11])
    hits = np.array([True, False, True, False, False, False, True])
    acc.add(ImageMatch(scores, hits, np.zeros(7, bool), np.array([0.9, 0.4, 0.11]), 3))
    assert acc.operating_point(beta=1.0) == {
        "score": 0.4,
        "beta": 1.0,
        "f_beta": 0.6667,
        "precision": 0.6667,
        "recall": 0.6667,
    }
    assert acc.operating_point() == {
        "score": 0.1,
        "beta": 2.0,
        "f_beta": 0.7895,
        "precision": 0.4286,
        "recall": 1.0,
    }
    assert ClassAccumulator().operating_point() is None


def test_match_ignores_difficult_and_duplicates() -> None:
    gt = np.array([[0, 0, 10, 10], [20, 20, 30, 30]], float)
    boxes = np.array([[0, 0, 10, 10], [0, 0, 10, 11], [20, 20, 30, 30]], float)
    result = match(boxes, np.array([0.9, 0.8, 0.7]), gt, np.array([False, True]))
    assert result.true_positive.tolist() == [True, False, False]  # a duplicate is a miss
    assert result.ignored.tolist() == [False, False, True]  # found a difficult one: no count
    assert result.positives == 1 and result.hit_score.tolist() == [0.9, -1.0]


@pytest.mark.parametrize("rotation", [cv2.ROTATE_90_CLOCKWISE, cv2.ROTATE_90_COUNTERCLOCKWISE])
def test_boxes_map_back_to_the_raw_image(rotation: int) -> None:
    raw = np.zeros((48, 64), np.uint8)
    raw[5:12, 40:60] = 1
    ys, xs = np.nonzero(cv2.rotate(raw, rotation))
    upright_box = np.array([[xs.min(), ys.min(), xs.max() + 1, ys.max() + 1]], float)
    assert boxes_to_raw(upright_box, rotation, (64, 48)).tolist() == [[40, 5, 60, 12]]


def test_spot_images_turned_upright_stand_the_bear_up(make_scene) -> None:
    """A sitting bear is taller than wide; Spot's rolled raw image shows it lying on its side."""
    scene = make_scene([{"name": "bear", "class": "teddy_bear", "x": 1.5, "y": -0.6}])
    with World(scene) as world:
        frame = world.capture("spot_left", segmentation=True)
        mask = (frame.image_segmentation == world.objects["bear"]).astype(np.uint8)
    for image, tall in ((mask, False), (cv2.rotate(mask, PROFILES["spot"].upright), True)):
        ys, xs = np.nonzero(image)
        assert (np.ptp(ys) > np.ptp(xs)) == tall


@pytest.mark.parametrize("camera", ["wrist", "spot"])
def test_model_runs_at_its_input_size(camera: str) -> None:
    spec = ModelSpec.for_camera(camera)
    model = build_model(spec).eval()
    width, height = spec.input_size
    channels = 1 if spec.grayscale else 3
    with torch.inference_mode():
        out = model([torch.rand(channels, height, width)])[0]
    assert set(out) == {"boxes", "scores", "labels"}
    anchors = model.anchor_generator.pixel_wh[0]
    assert anchors[0, 0] == anchors[0, 1], "the first anchor is square in pixels"


def test_full_preset_keeps_boxes_and_labels_together() -> None:
    torch.manual_seed(0)
    data = VocDetection(
        SAMPLES / "sample_wrist",
        "train",
        transforms=train_transforms("full", crop_size=CROP_SIZES["wrist"], grayscale=False),
    )
    for i in range(len(data)):
        image, target = data[i]
        assert image.shape[1:] == CROP_SIZES["wrist"] and image.dtype == torch.float32
        n = len(target["boxes"])
        assert len(target["labels"]) == len(target["difficult"]) == len(target["distance"]) == n
        boxes = target["boxes"]
        assert bool((boxes[:, 2:] > boxes[:, :2]).all())
        assert bool((boxes[:, 2] <= image.shape[2]).all() and (boxes[:, 3] <= image.shape[1]).all())


@pytest.mark.parametrize("camera", ["wrist", "spot"])
def test_two_training_steps_lower_the_loss(camera: str) -> None:
    torch.manual_seed(0)
    profile = PROFILES[camera]
    data = VocDetection(SAMPLES / f"sample_{camera}", "train", grayscale=profile.grayscale)
    images, targets = next(iter(DataLoader(data, batch_size=4, collate_fn=collate)))
    images = [i.float() / 255 for i in images]
    targets = [{k: t[k] for k in ("boxes", "labels")} for t in targets]
    model = build_model(ModelSpec.for_camera(camera)).train()
    optimizer = torch.optim.AdamW(model.parameters(), lr=1e-3)

    def loss() -> torch.Tensor:
        return sum(model(images, targets).values())

    with torch.no_grad():
        before = loss().item()
    for _ in range(2):
        optimizer.zero_grad()
        loss().backward()
        optimizer.step()
    with torch.no_grad():
        assert loss().item() < before


def test_train_writes_weights_that_load_and_resume(tmp_path: Path) -> None:
    out = tmp_path / "wrist.pt"
    config = TrainConfig(
        (SAMPLES / "sample_wrist",),
        "wrist",
        out,
        epochs=1,
        batch_size=4,
        max_steps=1,
        warmup_steps=1,
        checkpoint_dir=tmp_path,
    )
    summary = train_detector(config)
    assert out.is_file() and out.with_suffix(".png").is_file()
    sidecar = json.loads(out.with_suffix(".json").read_text())
    assert sidecar["classes"] == ["teddy_bear", "duck", "mug", "box"]
    assert sidecar["input_size"] == [512, 288] and "val_metrics" in sidecar["extra"]
    assert len(summary["history"]) == 1
    detector = Detector.load(out)  # weights_only=True
    assert isinstance(detector.detect_image(np.zeros((720, 1280, 3), np.uint8)), list)
    resumed = train_detector(TrainConfig(**{**config.__dict__, "epochs": 2, "resume": True}))
    assert [h["epoch"] for h in resumed["history"]] == [0, 1]
    with pytest.raises(ConfigError, match="already trained"):
        train_detector(TrainConfig(**{**config.__dict__, "epochs": 2, "resume": True}))


def test_calibration_moves_only_the_operating_point(tmp_path: Path) -> None:
    """Calibrating trained weights on a val split makes its operating point theirs, keeps the
    tensors and the training record, and says where the point came from."""
    wrist, spec = load_model("wrist")
    out = tmp_path / "wrist.pt"
    save_weights(wrist, dataclasses.replace(spec, score_threshold=0.99), out)  # off SCORE_GRID
    before = out.read_bytes()
    config = TrainConfig((SAMPLES / "sample_wrist",), "wrist", out, calibrate=True, batch_size=4)
    summary = train_detector(config)
    point = summary["val"]["operating_point"]
    calibrated = Detector.load(out)
    assert calibrated.score_threshold == point["score"] in SCORE_GRID
    assert calibrated.spec.extra["calibration"]["operating_point"] == point
    assert calibrated.spec.extra["val_metrics"] == spec.extra["val_metrics"]
    assert out.read_bytes() == before and not list(tmp_path.glob("*.partial.*"))
    train_detector(dataclasses.replace(config, score_threshold=0.35))
    chosen = Detector.load(out)
    assert chosen.score_threshold == 0.35
    assert chosen.spec.extra["calibration"]["operating_point"] == point


def test_a_detector_is_built_for_the_images_it_learns_from(tmp_path: Path) -> None:
    """Trained on images rendered at another size than its profile's, the network is built
    at theirs: weights from before a profile change are reproduced from such a dataset."""
    dataset = tmp_path / "small"
    generate_dataset(dataset, "spot", 4, seed=6, fractions=(0.5, 0.5, 0.0), size=(96, 128))
    out = tmp_path / "small.pt"
    config = TrainConfig(
        (dataset,), "spot", out, epochs=1, batch_size=2, max_steps=1, checkpoint_dir=tmp_path
    )
    train_detector(config)
    assert json.loads(out.with_suffix(".json").read_text())["input_size"] == [96, 128]
    assert load_model(out)[1].input_size == (96, 128) != PROFILES["spot"].input_size


def test_fine_tuning_starts_from_the_given_weights(tmp_path: Path) -> None:
    """From the shipped wrist weights, one step at a tiny learning rate already finds the sample's
    bears (from scratch one step finds none); weights of another camera's network are refused."""
    config = TrainConfig(
        (SAMPLES / "sample_wrist",),
        "wrist",
        tmp_path / "tuned.pt",
        epochs=1,
        batch_size=4,
        max_steps=1,
        lr=1e-7,
        warmup_steps=1,
        checkpoint_dir=tmp_path,
        init=resolve_weights("wrist"),
    )
    tuned = train_detector(config)
    assert tuned["best_val_teddy_ap50"] > 0.5
    sidecar = json.loads(config.out.with_suffix(".json").read_text())
    assert sidecar["extra"]["train"]["init"]
    # the detector reports boxes from the score that was best on the val split
    threshold = sidecar["extra"]["val_metrics"]["operating_point"]["score"]
    assert Detector.load(config.out).score_threshold == sidecar["score_threshold"] == threshold
    with pytest.raises(ConfigError, match="not a spot detector"):
        train_detector(dataclasses.replace(config, camera="spot", out=tmp_path / "spot.pt"))
    # weights run at another input size are the same tensors: they start a fine-tune too
    wrist, spec = load_model("wrist")
    bigger = tmp_path / "wrist_640.pt"
    save_weights(wrist, dataclasses.replace(spec, input_size=(640, 360)), bigger)
    resized = train_detector(dataclasses.replace(config, init=bigger, out=tmp_path / "re.pt"))
    assert resized["best_val_teddy_ap50"] > 0.5


def test_detection_bench_reports_recall_by_distance_and_speed(tmp_path: Path) -> None:
    result = benchmark_detector("wrist", SAMPLES / "sample_wrist", split="train")
    assert result["images"] == 12 and result["latency"]["frames"] >= 100
    table = result["recall_by_distance"]
    assert sum(row["bears"] for row in table) == result["teddy_bear_instances"] > 0
    assert all(
        0.0 <= row["recall_95"][0] <= row["recall"] <= row["recall_95"][1] <= 1.0 for row in table
    )
    on_bears, away = (
        result[f"false_bears_{k}_per_100_images"] for k in ("on_bears", "away_from_bears")
    )
    assert on_bears + away == pytest.approx(result["false_bears_per_100_images"], abs=0.02)
    assert 0.0 <= result["false_bears_on_distractors_per_100_images"] <= away
    files = write_detection_report([result], tmp_path)
    assert [f.name for f in files] == ["detection.json", "detection.md", "detection.png"]
    assert "| wrist | 12 |" in files[1].read_text()
