"""The detectors exported as ONNX for a Jetson: detectNet's contract, the same detections in
onnxruntime as in PyTorch, `detect --backend onnx`, and bad options."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import onnx
import pytest
from typer.testing import CliRunner

from spotgrasp.cli import app
from spotgrasp.perception.datasets.data import CLASSES
from spotgrasp.perception.detection.backends import prepare_input
from spotgrasp.perception.detection.detect import read_image
from spotgrasp.perception.detection.detector import Detector
from spotgrasp.perception.detection.export import (
    ExportCheckFailed,
    compare_backends,
    export_detector,
    labels_path,
)

REPO = Path(__file__).resolve().parents[1]
BOX_PX, SCORE = 1.0, 1e-3  # issue 26's tolerances
MIN_IOU = 0.5


def spotgrasp(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "spotgrasp", *args],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=REPO,
    )


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> dict[str, Path]:
    """Both shipped models exported once: wrist through the CLI, over an earlier file (--force),
    spot through the library."""
    folder = tmp_path_factory.mktemp("onnx")
    wrist = folder / "wrist.onnx"
    wrist.write_text("an earlier export")
    result = spotgrasp("export-detector", "--model", "wrist", "--out", str(wrist), "--force")
    assert result.returncode == 0, result.stderr
    assert "detectnet --model=" in result.stdout
    spot = folder / "spot.onnx"
    summary = export_detector("spot", spot)
    assert summary["check"]["images"] == 16 and summary["input"]["shape"] == [1, 3, 640, 480]
    assert sorted(p.name for p in folder.iterdir()) == [
        "spot.labels.txt",
        "spot.onnx",
        "wrist.labels.txt",
        "wrist.onnx",
    ]  # nothing partial left behind
    return {"wrist": wrist, "spot": spot}


@pytest.mark.parametrize("model", ["wrist", "spot"])
def test_export_is_a_valid_onnx_graph_in_detectnets_contract(exported, model: str) -> None:
    path = exported[model]
    onnx.checker.check_model(str(path), full_check=True)
    graph = onnx.load(str(path)).graph
    shapes = {
        v.name: [d.dim_value for d in v.type.tensor_type.shape.dim]
        for v in [*graph.input, *graph.output]
    }
    width, height = Detector.load(model).spec.input_size
    assert [v.name for v in graph.input] == ["input_0"]
    assert shapes["input_0"] == [1, 3, height, width]  # detectNet feeds RGB, Spot's model too
    anchors = shapes["scores"][1]
    assert shapes["scores"] == [1, anchors, len(CLASSES) + 1] and anchors > 1000
    assert shapes["boxes"] == [1, anchors, 4]
    assert not any(node.op_type == "NonMaxSuppression" for node in graph.node)
    labels = labels_path(path).read_text().splitlines()
    assert labels == ["BACKGROUND", *CLASSES]


@pytest.mark.parametrize("model", ["wrist", "spot"])
def test_onnxruntime_gives_pytorchs_boxes_and_scores(exported, model: str) -> None:
    torch_detector, onnx_detector = Detector.load(model), Detector.load(exported[model])
    assert onnx_detector.backend.name == "onnx" and onnx_detector.backend.channels == 3
    spec = torch_detector.spec
    px = np.array(spec.input_size * 2)
    found = 0
    for image_file in sorted((REPO / "datasets" / f"sample_{model}" / "JPEGImages").glob("*.jpg")):
        image = read_image(image_file, grayscale=spec.grayscale)
        scores, boxes = onnx_detector.backend(prepare_input(image, spec.input_size, 3))
        ref_scores, ref_boxes = torch_detector.backend(
            prepare_input(image, spec.input_size, spec.channels)
        )
        assert np.allclose(scores.sum(axis=1), 1.0, atol=1e-5)  # a softmax, background included
        assert boxes.min() >= 0.0 and boxes.max() <= 1.0  # normalised corners
        assert np.abs(scores - ref_scores).max() <= SCORE
        assert (np.abs(boxes - ref_boxes) * px).max() <= BOX_PX
        ours, theirs = onnx_detector.detect_image(image), torch_detector.detect_image(image)
        assert [d.label for d in ours] == [d.label for d in theirs]
        for a, b in zip(ours, theirs, strict=True):
            assert abs(a.score - b.score) <= SCORE
            assert np.abs(a.box_xyxy - b.box_xyxy).max() <= BOX_PX
        found += len(theirs)
    assert found >= 16  # the sample images hold objects the models find


class _Shifted:
    """A backend whose boxes are off by 2 px at the wrist input: the check must refuse it."""

    def __init__(self, backend):
        self.backend, self.name, self.channels = backend, "shifted", backend.channels

    def __call__(self, batch):
        scores, boxes = self.backend(batch)
        return scores, boxes + 2.0 / 512


def test_the_exporters_check_refuses_a_graph_that_differs(exported) -> None:
    reference = Detector.load("wrist")
    candidate = Detector(_Shifted(Detector.load(exported["wrist"]).backend), reference.spec)
    with pytest.raises(ExportCheckFailed, match="onnxruntime"):
        compare_backends(reference, candidate, REPO / "datasets" / "sample_wrist")


def test_detect_with_the_onnx_backend_finds_the_bear(exported) -> None:
    # configs/scene.yaml: the bear 3 m ahead of the wrist camera, as the torch backend finds it
    result = spotgrasp(
        "detect",
        "--scene",
        "configs/scene.yaml",
        "--camera",
        "wrist",
        "--backend",
        "onnx",
        "--model",
        str(exported["wrist"]),
        "--json",
    )
    assert result.returncode == 0, result.stderr
    found = json.loads(result.stdout)
    assert found["backend"] == "onnx" and found["latency_ms"] > 0
    bear = next(t for t in found["truth"] if t["name"] == "bear")
    assert bear["best_iou"] >= MIN_IOU, found


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["export-detector", "--model", "nosuch", "--out", "x.onnx"], "no detector weights"),
        (["export-detector", "--model", "wrist", "--out", "x.txt"], "expected a .onnx"),
        (["export-detector", "--model", "wrist", "--out", "README.md/x.onnx"], "cannot make"),
        (["detect", "--image", "x.png", "--backend", "onnx"], "--backend onnx"),
        (["detect", "--image", "x.png", "--backend", "tensorrt"], "--backend"),
    ],
    ids=["unknown-model", "not-onnx", "unwritable-out", "onnx-without-file", "unknown-backend"],
)
def test_bad_options_exit_2_with_one_line(args: list[str], message: str) -> None:
    result = CliRunner().invoke(app, args)  # in this process: the modules are loaded
    assert result.exit_code == 2, result.output
    assert len(result.stderr.strip().splitlines()) == 1 and message in result.stderr


def test_an_existing_export_is_kept_without_force(exported) -> None:
    before = exported["wrist"].read_bytes()
    args = ["export-detector", "--model", "wrist", "--out", str(exported["wrist"])]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2 and "--force" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert exported["wrist"].read_bytes() == before
