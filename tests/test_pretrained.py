"""torchvision's pretrained checkpoints from local files (issue 34): COCO's SSDLite320 run as a
detector (`coco:FILE`) with our labels, a bad checkpoint refused in one line, and fine-tunes
started from COCO's detector or an ImageNet backbone. The checkpoints are generated here, with
the real files' keys and shapes (nothing can be downloaded)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch
from torchvision.models import mobilenet_v3_large
from torchvision.models.detection import ssdlite320_mobilenet_v3_large
from typer.testing import CliRunner

from spotgrasp.cli import app
from spotgrasp.perception.detection.detector import Detector, ModelSpec, load_model
from spotgrasp.perception.detection.export import export_detector
from spotgrasp.perception.detection.pretrained import COCO_CATEGORIES, COCO_SCORE, IMAGENET_BACKBONE
from spotgrasp.perception.detection.train import TrainConfig, initial_model, train_detector

REPO = Path(__file__).resolve().parents[1]
SAMPLE = REPO / "datasets" / "sample_wrist"
TEDDY, CUP = COCO_CATEGORIES.index("teddy bear"), COCO_CATEGORIES.index("cup")  # 88, 47
CLASS_LAYERS = "head.classification_head.module_list"


def coco_checkpoint(path: Path, favour: int | None = None, **build) -> Path:
    """A COCO-layout SSDLite320 state dict, seeded, its class layers' biases making class
    `favour` win at every anchor."""
    torch.manual_seed(0)
    model = ssdlite320_mobilenet_v3_large(weights=None, weights_backbone=None, **build)
    if favour is not None:
        with torch.no_grad():
            for block in model.head.classification_head.module_list:
                block[1].bias.view(-1, len(COCO_CATEGORIES))[:, favour] += 8.0
    torch.save(model.state_dict(), path)
    return path


@pytest.fixture(scope="module")
def coco_file(tmp_path_factory) -> Path:
    return coco_checkpoint(tmp_path_factory.mktemp("coco") / "coco.pth", TEDDY)


@pytest.fixture(scope="module")
def imagenet_file(tmp_path_factory) -> Path:
    torch.manual_seed(1)
    path = tmp_path_factory.mktemp("imagenet") / "mobilenet_v3_large.pth"
    torch.save(mobilenet_v3_large(weights=None).state_dict(), path)
    return path


def sample_rgb(size: tuple[int, int] | None = None) -> np.ndarray:
    image = cv2.imread(str(sorted((SAMPLE / "JPEGImages").glob("*.jpg"))[0]))[..., ::-1]
    return np.ascontiguousarray(image if size is None else cv2.resize(image, size))


def parameters(model: torch.nn.Module, prefix: str) -> list[torch.Tensor]:
    """The named parameters under `prefix`, in order (no batch-norm statistics: training
    moves those even at a zero learning rate)."""
    return [p.detach() for name, p in model.named_parameters() if name.startswith(prefix)]


def test_coco_classes_map_to_ours_and_keep_their_names(tmp_path: Path) -> None:
    detector = Detector.load(f"coco:{coco_checkpoint(tmp_path / 'cup.pth', CUP)}")
    classes = detector.spec.classes
    assert len(classes) == 90 and classes[TEDDY - 1] == "teddy_bear" and classes[CUP - 1] == "mug"
    assert classes[0] == "person" and detector.score_threshold == COCO_SCORE
    assert {d.label for d in detector.detect_image(sample_rgb())} == {"mug"}


def test_coco_detector_gives_torchvisions_detections_labelled_ours(coco_file: Path, capfd) -> None:
    """Through `Detector` (input prepared by us, folded batch norms, our post-processing) the
    COCO model finds what torchvision's own forward finds, its class 88 as teddy_bear."""
    detector = Detector.load(f"coco:{coco_file}")
    assert detector.spec.input_size == (320, 320) and detector.spec.layout == "ssdlite320"
    image = sample_rgb((320, 320))  # at the input size, so no resize can differ
    found = detector.detect_image(image)
    assert found and {d.label for d in found} == {"teddy_bear"}
    assert all(d.score >= COCO_SCORE for d in found)
    network, _ = load_model(f"coco:{coco_file}")
    with torch.inference_mode():
        out = network([torch.from_numpy(image).permute(2, 0, 1) / 255.0])[0]
    sure = out["scores"] > COCO_SCORE
    assert set(out["labels"][sure].tolist()) == {TEDDY} and int(sure.sum()) == len(found)
    for d, box, score in zip(found, out["boxes"][sure], out["scores"][sure], strict=True):
        assert abs(d.score - float(score)) < 1e-4 and np.allclose(d.box_xyxy, box, atol=1e-2)
    # the same through the command, on a photo-sized image resized to 320 x 320
    path = str(sorted((SAMPLE / "JPEGImages").glob("*.jpg"))[0])
    result = CliRunner().invoke(
        app, ["detect", "--image", path, "--model", f"coco:{coco_file}", "--json"]
    )
    assert result.exit_code == 0, result.output
    detections = json.loads(capfd.readouterr().out)["detections"]  # the command writes to fd 1
    assert detections and {d["label"] for d in detections} == {"teddy_bear"}


def bad_checkpoint(kind: str, path: Path) -> Path:
    if kind == "wrong-shape":  # COCO's network for 5 classes, not 91
        return coco_checkpoint(path, num_classes=5)
    if kind == "not-torch":
        path.write_text("not a checkpoint")
    elif kind == "not-a-state-dict":
        torch.save({"epoch": 3}, path)
    return path


@pytest.mark.parametrize(
    ("kind", "message"),
    [
        # what it expected: the first class layer, 6 anchors x 91 classes
        ("wrong-shape", "30 x 672 x 1 x 1 in the file, 546 x 672 x 1 x 1 expected"),
        ("not-torch", "not a PyTorch state dict"),
        ("not-a-state-dict", "not a state dict"),
        ("missing", "no such checkpoint file"),
    ],
)
def test_a_bad_coco_checkpoint_is_one_line_and_exit_2(tmp_path: Path, kind, message) -> None:
    checkpoint = bad_checkpoint(kind, tmp_path / "bad.pth")
    args = ["detect", "--image", str(sorted((SAMPLE / "JPEGImages").glob("*.jpg"))[0])]
    result = CliRunner().invoke(app, [*args, "--model", f"coco:{checkpoint}"])
    assert result.exit_code == 2, result.output
    assert len(result.stderr.strip().splitlines()) == 1 and message in result.stderr
    assert "Traceback" not in result.output


def class_layer(name: str) -> bool:
    """A class block's last convolution (`module_list.<level>.1.*`), the one sized by classes."""
    return name.startswith(CLASS_LAYERS) and name[len(CLASS_LAYERS) :].split(".")[2] == "1"


def fine_tune(init: Path, tmp_path: Path) -> tuple[torch.nn.Module, ModelSpec, TrainConfig]:
    """One step of one epoch at a zero learning rate: what is saved is what training began
    from, as far as the parameters go."""
    config = TrainConfig(
        (SAMPLE,),
        "wrist",
        tmp_path / "tuned.pt",
        epochs=1,
        batch_size=2,
        max_steps=1,
        lr=0.0,
        warmup_steps=1,
        checkpoint_dir=tmp_path,
        init=init,
    )
    summary = train_detector(config)
    assert len(summary["history"]) == 1 and np.isfinite(summary["history"][0]["losses"]["loss"])
    return *load_model(config.out), config


def test_fine_tuning_from_coco_keeps_its_network_and_its_bear(coco_file: Path, tmp_path) -> None:
    tuned, spec, config = fine_tune(coco_file, tmp_path)
    assert spec.layout == "ssdlite320" and spec.input_size == (320, 320)
    assert spec.classes == ModelSpec.for_camera("wrist").classes
    assert spec.extra["init"] == {"file": str(coco_file), "kind": "coco"}
    coco = torch.load(coco_file, weights_only=True)
    trained = {name: p.detach() for name, p in tuned.named_parameters()}
    for name, value in trained.items():
        if not class_layer(name):  # backbone, extras, regression head, class blocks' convs
            assert torch.allclose(value, coco[name], atol=1e-6), name
    rows = {0: 0, 1: TEDDY, 3: CUP}  # ours: background, teddy_bear, mug
    for level in range(6):
        for tensor in ("weight", "bias"):
            key = f"{CLASS_LAYERS}.{level}.1.{tensor}"
            mine = trained[key].view(6, len(spec.classes) + 1, -1)  # 6 anchors per cell
            theirs = coco[key].view(6, len(COCO_CATEGORIES), -1)
            for ours, row in rows.items():
                assert torch.allclose(mine[:, ours], theirs[:, row], atol=1e-6), (key, ours)
    # it detects as the bear-favouring checkpoint did, under our label
    found = Detector.load(config.out).detect_image(sample_rgb())
    assert found and {d.label for d in found} == {"teddy_bear"}
    # the checkpoint knows its network: a resumed fine-tune rebuilds COCO's, not ours
    resumed = train_detector(dataclasses.replace(config, epochs=2, resume=True, init=None))
    assert [h["epoch"] for h in resumed["history"]] == [0, 1]
    assert load_model(config.out)[1].layout == "ssdlite320"


def test_fine_tuning_from_an_imagenet_backbone(imagenet_file: Path, tmp_path: Path) -> None:
    tuned, spec, _ = fine_tune(imagenet_file, tmp_path)
    assert (spec.width_mult, spec.reduced_tail) == (1.0, False) == tuple(IMAGENET_BACKBONE.values())
    assert spec.layout == "spotgrasp" and spec.input_size == (512, 288)
    assert spec.extra["init"]["kind"] == "imagenet"
    classifier = mobilenet_v3_large(weights=None)
    classifier.load_state_dict(torch.load(imagenet_file, weights_only=True))
    theirs = parameters(classifier, "features.")
    ours = parameters(tuned, "backbone.stages.")
    assert len(ours) == len(theirs) > 100
    for mine, value in zip(ours, theirs, strict=True):
        assert torch.allclose(mine, value, atol=1e-6)


@pytest.mark.parametrize("kind", ["coco", "imagenet"])
def test_a_gray_camera_reads_the_colour_stem_summed(coco_file, imagenet_file, kind) -> None:
    file, stem = {
        "coco": (coco_file, "backbone.features.0.0.0.weight"),
        "imagenet": (imagenet_file, "features.0.0.weight"),
    }[kind]
    model, spec = initial_model(file, ModelSpec.for_camera("spot"))
    ours = next(p for n, p in model.named_parameters() if n.endswith(".0.0.0.weight"))
    colour = torch.load(file, weights_only=True)[stem]
    assert spec.grayscale and ours.shape[1] == 1
    assert torch.allclose(ours.detach(), colour.sum(dim=1, keepdim=True))


def test_an_unknown_or_misshapen_init_is_one_line_and_exit_2(tmp_path: Path) -> None:
    torch.save({"fc.weight": torch.zeros(2, 2)}, tmp_path / "other.pth")
    coco_checkpoint(tmp_path / "wrong.pth", num_classes=5)
    args = ["train-detector", "--dataset", str(SAMPLE), "--out", str(tmp_path / "x.pt")]
    for init, message in (("other.pth", "neither spotgrasp"), ("wrong.pth", "shapes differ")):
        result = CliRunner().invoke(app, [*args, "--init", str(tmp_path / init)])
        assert result.exit_code == 2, result.output
        assert len(result.stderr.strip().splitlines()) == 1 and message in result.stderr


def test_coco_detector_exports_for_the_jetson(coco_file: Path, tmp_path: Path) -> None:
    summary = export_detector(f"coco:{coco_file}", tmp_path / "coco.onnx")
    assert summary["input"]["shape"] == [1, 3, 320, 320]
    assert (
        summary["outputs"]["scores"][2] == len(COCO_CATEGORIES) and summary["check"]["detections"]
    )
    labels = Path(summary["labels"]).read_text().splitlines()
    assert labels[0] == "BACKGROUND" and labels[TEDDY] == "teddy_bear" and labels[CUP] == "mug"
    onnx = Detector.load(tmp_path / "coco.onnx")  # its sidecar travels in the file
    assert onnx.score_threshold == COCO_SCORE and onnx.spec.layout == "ssdlite320"
