"""`export-detector`: a trained detector as an ONNX file for jetson-inference's detectNet.

detectNet's contract for an ONNX SSD (FACTS §7, dusty-nv/pytorch-ssd's onnx_export.py): input
`input_0`, 1 x 3 x H x W normalised to [-1, 1]; outputs `scores`, 1 x N x C softmax with class 0
the background, and `boxes`, 1 x N x 4 corners normalised to [0, 1]; no NMS (it clusters boxes
itself); a labels file, one class a line, background first. The graph is `SSDGraph`, the one the
PyTorch backend runs. Before the file is put in place it passes `onnx.checker` and gives, in
onnxruntime, the PyTorch detector's detections on the camera's committed sample dataset. The only
module that imports onnx.
"""

from __future__ import annotations

import json
import os
import statistics
import time
import warnings
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
import onnx
import torch
from torch import Tensor, nn

from spotgrasp.config import ConfigError
from spotgrasp.files import partial_path_for, write_text
from spotgrasp.perception.detection.backends import (
    INPUT_NAME,
    OUTPUT_NAMES,
    SPEC_KEY,
    Backend,
    OnnxBackend,
    prepare_input,
)
from spotgrasp.perception.detection.detect import read_image
from spotgrasp.perception.detection.detector import (
    INFERENCE_THREADS,
    ONNX_SUFFIX,
    WEIGHTS_DIR,
    Detector,
    resolve_weights,
)
from spotgrasp.perception.types import Detection

OPSET = 17  # torch's legacy exporter; the dynamo one fails on torchvision's batched_nms (FACTS §7)
LUMA_RGB = (0.299, 0.587, 0.114)  # ITU-R BT.601 weights, as cv2.COLOR_RGB2GRAY (Spot's training)
BACKGROUND = "BACKGROUND"  # class 0 in detectNet's labels file (pytorch-ssd's name for it)
BOX_TOLERANCE_PX = 1.0  # PyTorch and onnxruntime agree this closely, or the export fails (issue 26)
SCORE_TOLERANCE = 1e-3
SAMPLE_DATASETS = WEIGHTS_DIR.parent / "datasets"  # sample_wrist, sample_spot: committed


class ExportCheckFailed(RuntimeError):
    """The exported file does not behave as the PyTorch model: it is not put in place."""


@dataclass(frozen=True)
class ExportCheck:
    """onnxruntime against PyTorch on a sample dataset: the largest differences of the raw
    outputs over every anchor and class, the detections both found, and each one's speed."""

    dataset: str
    images: int
    max_score_diff: float
    max_box_diff_px: float  # at the network's input size
    detections: int  # each backend's, after the same post-processing (equal, or the check fails)
    score_threshold: float
    torch_ms: float  # median `Detector.detect_image` per image, one thread
    onnx_ms: float


class GrayFromRgb(nn.Module):
    """detectNet feeds three channels; the Spot model reads one, their luma. Normalising is the
    same affine map on every channel and the weights sum to 1, so the luma of the normalised
    channels is the normalised luma the model was trained on."""

    def __init__(self):
        super().__init__()
        self.register_buffer("weights", torch.tensor(LUMA_RGB).view(1, 3, 1, 1))

    def forward(self, image: Tensor) -> Tensor:
        return (image * self.weights).sum(dim=1, keepdim=True)


def labels_path(onnx_file: Path) -> Path:
    """The labels file beside an export: `wrist.onnx` -> `wrist.labels.txt`."""
    return onnx_file.with_suffix(".labels.txt")


def export_detector(model: str | Path, out: Path, *, force: bool = False) -> dict:
    """Export `model` (wrist, spot or a .pt file) to `out` (.onnx) and its labels file, after
    checking the export; without `force`, existing files are a one-line error."""
    weights = resolve_weights(model)
    if weights.suffix == ONNX_SUFFIX:
        raise ConfigError(f"--model: {weights} is already ONNX; export from .pt weights")
    _check_out(out, force)
    detector = Detector.load(weights)
    spec = detector.spec
    width, height = spec.input_size
    graph = detector.backend.graph
    network = nn.Sequential(GrayFromRgb(), graph) if spec.grayscale else graph
    partial = partial_path_for(out)
    try:
        with warnings.catch_warnings():
            # the trace keeps torchvision's box decoding's 0.5 tensors as constants, as it should
            warnings.simplefilter("ignore", torch.jit.TracerWarning)
            torch.onnx.export(
                network,
                (torch.zeros(1, 3, height, width),),
                str(partial),
                input_names=[INPUT_NAME],
                output_names=list(OUTPUT_NAMES),
                opset_version=OPSET,
                dynamo=False,
            )
        exported = onnx.load(str(partial))
        sidecar = replace(spec, extra={**spec.extra, "exported_from": str(weights)})
        onnx.helper.set_model_props(exported, {SPEC_KEY: json.dumps(sidecar.to_json())})
        onnx.save(exported, str(partial))
        onnx.checker.check_model(str(partial), full_check=True)
        onnx_detector = Detector(OnnxBackend(partial, threads=INFERENCE_THREADS), spec)
        check = compare_backends(detector, onnx_detector, SAMPLE_DATASETS / f"sample_{spec.camera}")
        labels = write_text(labels_path(out), "\n".join((BACKGROUND, *spec.classes)) + "\n")
        partial.replace(out)
    except OSError as error:  # a full disk, a read-only folder (which root's os.access allows)
        raise ConfigError(f"--out: cannot write {out}: {error.strerror or error}") from None
    finally:
        partial.unlink(missing_ok=True)
    return {
        "onnx": str(out),
        "labels": str(labels),
        "weights": str(weights),
        "camera": spec.camera,
        "input": {"name": INPUT_NAME, "shape": [1, 3, height, width], "range": [-1.0, 1.0]},
        "outputs": {
            "scores": [1, len(graph.anchors), len(spec.classes) + 1],
            "boxes": [1, len(graph.anchors), 4],
        },
        "grayscale": spec.grayscale,
        "opset": OPSET,
        "bytes": out.stat().st_size,
        "check": asdict(check),
        "detectnet": (
            f"detectnet --model={out} --labels={labels} --input-blob={INPUT_NAME} "
            f"--output-cvg={OUTPUT_NAMES[0]} --output-bbox={OUTPUT_NAMES[1]} "
            f"--threshold={spec.score_threshold:g} INPUT OUTPUT"
        ),
    }


def _check_out(out: Path, force: bool) -> None:
    """`out` names a new (or, with `force`, replaceable) .onnx file in a writable folder."""
    if out.suffix != ONNX_SUFFIX:
        raise ConfigError(f"--out: expected a {ONNX_SUFFIX} file name, got '{out}'")
    for target in (out, labels_path(out)):
        if target.exists() and not (force and target.is_file()):
            raise ConfigError(f"--out: {target} exists; pass --force to replace it")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ConfigError(f"--out: cannot make {out.parent}: {error.strerror}") from None
    if not os.access(out.parent, os.W_OK):
        raise ConfigError(f"--out: {out.parent} is not writable")


def compare_backends(reference: Detector, candidate: Detector, dataset: Path) -> ExportCheck:
    """Run both detectors on every image of a VOC dataset; `ExportCheckFailed` unless raw
    outputs and detections agree within BOX_TOLERANCE_PX and SCORE_TOLERANCE."""
    paths = sorted((dataset / "JPEGImages").glob("*.jpg"))
    if not paths:
        raise ConfigError(f"{dataset}: no sample images to check the export against")
    width, height = reference.spec.input_size
    input_px = np.array([width, height] * 2, np.float32)
    score_diff = box_diff = 0.0
    times: dict[str, list[float]] = {"torch": [], "onnx": []}
    found = 0
    for path in paths:
        image = read_image(path, grayscale=reference.spec.grayscale)
        (ref_scores, ref_boxes), (scores, boxes) = (
            _raw(d.backend, image, reference.spec.input_size) for d in (reference, candidate)
        )
        score_diff = max(score_diff, float(np.abs(scores - ref_scores).max()))
        box_diff = max(box_diff, float((np.abs(boxes - ref_boxes) * input_px).max()))
        detections = []
        for detector, name in ((reference, "torch"), (candidate, "onnx")):
            start = time.perf_counter()
            detections.append(detector.detect_image(image))
            times[name].append(time.perf_counter() - start)
        _same_detections(*detections, path)
        found += len(detections[0])
    if score_diff > SCORE_TOLERANCE or box_diff > BOX_TOLERANCE_PX:
        raise ExportCheckFailed(
            f"onnxruntime differs from PyTorch by up to {score_diff:.2g} in score and "
            f"{box_diff:.2g} px in box on {dataset}"
        )
    return ExportCheck(
        dataset=str(dataset),
        images=len(paths),
        max_score_diff=score_diff,
        max_box_diff_px=box_diff,
        detections=found,
        score_threshold=reference.score_threshold,
        torch_ms=round(1000 * statistics.median(times["torch"]), 2),
        onnx_ms=round(1000 * statistics.median(times["onnx"]), 2),
    )


def _raw(backend: Backend, image: np.ndarray, input_size: tuple[int, int]) -> tuple:
    return backend(prepare_input(image, input_size, backend.channels))


def _same_detections(expected: list[Detection], got: list[Detection], path: Path) -> None:
    """Each detection has its match, of its class, within the tolerances (order aside: equal
    scores may swap)."""
    unmatched = list(got)
    for want in expected:
        match = next(
            (
                d
                for d in unmatched
                if d.label == want.label
                and np.abs(d.box_xyxy - want.box_xyxy).max() <= BOX_TOLERANCE_PX
                and abs(d.score - want.score) <= SCORE_TOLERANCE
            ),
            None,
        )
        if match is None:
            raise ExportCheckFailed(f"{path.name}: onnxruntime misses PyTorch's {want.to_json()}")
        unmatched.remove(match)
    if unmatched:
        raise ExportCheckFailed(f"{path.name}: onnxruntime adds {unmatched[0].to_json()}")
