"""The shipped detectors on the configs/ scenes, and `detect`'s handling of bad input."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch

from spotgrasp.config import ConfigError, load_scene
from spotgrasp.perception.datasets.data import CLASSES
from spotgrasp.perception.detection.detect import detect_in_image, detect_in_scene
from spotgrasp.perception.detection.detector import Detector, load_model
from spotgrasp.perception.detection.metrics import iou_matrix
from spotgrasp.perception.detection.oracle import box_from_mask
from spotgrasp.sim.robot import LOOK_FAR_POSE
from spotgrasp.sim.world import World

REPO = Path(__file__).resolve().parents[1]
MIN_IOU = 0.5


def bear_iou(result: dict) -> float:
    bear = next(t for t in result["truth"] if t["name"] == "bear")
    return bear["best_iou"]


@pytest.mark.parametrize(
    ("scene", "camera"),
    [("scene.yaml", "wrist"), ("spot_camera_teddy.yaml", "spot_left")],
    ids=["wrist-3m", "spot-front-0.9m"],
)
def test_shipped_weights_find_the_bear_in_config_scenes(scene: str, camera: str) -> None:
    result = detect_in_scene(load_scene(REPO / "configs" / scene), camera)
    assert bear_iou(result) >= MIN_IOU, result
    assert {"camera", "detections", "latency_ms", "truth"} <= set(result)


# Bears at the top edge of the wrist image in the look pose, 70-86 % of them in view, that the
# shipped wrist model scores 0.09, 0.21 and 0.27, under its 0.30 operating point (issue 24)
TOP_EDGE_BEARS = [(4.35, 0.0, 3.24), (4.35, -0.5, 1.79), (4.45, 0.0, 1.0)]


@pytest.mark.xfail(
    strict=True,
    reason="the shipped wrist model misses them; the fine-tune on datasets/wrist_edge is to come "
    "(datasets/README.md): ship it only with this test passing",
)
@pytest.mark.parametrize(("x", "y", "yaw"), TOP_EDGE_BEARS)
def test_a_bear_cut_by_the_top_of_the_wrist_image_is_detected(make_scene, x, y, yaw) -> None:
    bear = {"name": "bear", "class": "teddy_bear", "x": x, "y": y, "yaw": yaw}
    with World(make_scene([bear])) as world:
        frame = world.capture("wrist", segmentation=True)
        truth = box_from_mask(frame.image_segmentation, world.objects["bear"])
    assert truth[1] == 0  # cut by the top border
    found = [d for d in Detector.load("wrist").detect(frame) if d.label == "teddy_bear"]
    assert any(iou_matrix(d.box_xyxy, truth)[0, 0] >= MIN_IOU for d in found), found


def test_spot_front_camera_finds_the_bear_at_1_5_m(make_scene, tmp_path: Path) -> None:
    # Spot's front-left camera (body (0.42, 0.04, 0.02), 0.46 m up) looks 33 deg right, 20 deg
    # down (FACTS §2): a bear at (1.65, -0.75) is 1.5 m from it, near its optical axis.
    scene = make_scene([{"name": "bear", "class": "teddy_bear", "x": 1.65, "y": -0.75}])
    result = detect_in_scene(scene, "spot_left", out=tmp_path / "boxes.png")
    assert bear_iou(result) >= MIN_IOU, result
    assert cv2.imread(str(tmp_path / "boxes.png")).shape == (480, 640, 3)


def test_search_finds_the_bear_at_4_5_m() -> None:
    # configs/far_teddy.yaml: the bear 4.5 m ahead is ~60 x 90 px in the wrist image, ~25 x 35 px
    # at the model's input; the search's tiles see it at twice that.
    with World(load_scene(REPO / "configs" / "far_teddy.yaml")) as world:
        world.robot.reset_pose(world.robot.base_pose(), LOOK_FAR_POSE)
        frame = world.capture("wrist", segmentation=True)
        truth = box_from_mask(frame.image_segmentation, world.objects["bear"])
    found = Detector.load("wrist").detect(frame, search=True)
    bears = np.array([d.box_xyxy for d in found if d.label == "teddy_bear"]).reshape(-1, 4)
    assert len(bears) and iou_matrix(truth[None], bears).max() >= MIN_IOU, found


def test_the_detector_reports_what_the_trained_network_finds() -> None:
    # Detector folds the batch norms and prepares the input itself (for speed): same boxes
    image = next((REPO / "datasets" / "sample_wrist" / "JPEGImages").glob("*.jpg"))
    rgb = cv2.imread(str(image))[..., ::-1].copy()
    network, _ = load_model("wrist")
    with torch.inference_mode():
        out = network([torch.from_numpy(rgb).permute(2, 0, 1) / 255.0])[0]
    detector = Detector.load("wrist", score_threshold=0.3)
    assert not any(isinstance(m, torch.nn.BatchNorm2d) for m in detector.backend.graph.modules())
    found = detector.detect_image(rgb)
    sure = out["scores"] >= 0.3
    assert len(found) == int(sure.sum()) > 0
    for d, box, score, label in zip(
        found, out["boxes"][sure], out["scores"][sure], out["labels"][sure], strict=True
    ):
        assert d.label == CLASSES[int(label) - 1] and abs(d.score - float(score)) < 1e-4
        assert np.allclose(d.box_xyxy, box.numpy(), atol=1e-2)


def test_image_file_gives_json_detections(tmp_path: Path) -> None:
    image = REPO / "datasets" / "sample_wrist" / "JPEGImages"
    result = detect_in_image(next(image.glob("*.jpg")), model="wrist")
    # by default the weights' own operating point; a given threshold overrides it
    assert result["score_threshold"] == Detector.load("wrist").spec.score_threshold
    for d in result["detections"]:
        assert set(d) == {"label", "score", "bbox_xyxy"} and len(d["bbox_xyxy"]) == 4
        assert d["score"] >= result["score_threshold"]
    strict = detect_in_image(next(image.glob("*.jpg")), model="wrist", score_threshold=0.9)
    assert strict["score_threshold"] == 0.9
    assert all(d["score"] >= 0.9 for d in strict["detections"])


def test_bad_image_and_missing_weights_are_config_errors(tmp_path: Path) -> None:
    fake = tmp_path / "photo.png"
    fake.write_text("not an image")
    with pytest.raises(ConfigError, match="not a readable image"):
        detect_in_image(fake)
    with pytest.raises(ConfigError, match="no such image file"):
        detect_in_image(tmp_path / "missing.png")
    with pytest.raises(ConfigError, match="no detector weights"):
        detect_in_image(fake, model=tmp_path / "none.pt")
    gray = np.zeros((10, 10), np.uint8)
    cv2.imwrite(str(tmp_path / "ok.png"), gray)
    with pytest.raises(ConfigError, match="--out"):
        detect_in_image(tmp_path / "ok.png", out=tmp_path / "boxes.txt")


@pytest.mark.parametrize(
    "args",
    [["--image", "no/such.png"], ["--image", "README.md"], ["--image", "x.png", "--model", "n.pt"]],
    ids=["missing-image", "not-an-image", "missing-weights"],
)
def test_cli_bad_input_exits_2(args: list[str]) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "spotgrasp", "detect", *args],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=REPO,
    )
    assert result.returncode == 2, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.stderr
