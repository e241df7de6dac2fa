"""Detector benchmark (the report's Tables 5.1/5.2, done better): on a held-out split, VOC mAP@0.5,
teddy_bear recall and precision in distance bins, false bears per 100 images, and the latency
of the whole `Detector` (resize, upright turn, model, box mapping) on raw-size camera images."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from pathlib import Path

import cv2
import matplotlib
import numpy as np
import torch
from torch.utils.data import DataLoader

from spotgrasp.files import save_figure, write_report
from spotgrasp.perception.datasets.data import (
    CLASSES,
    PROFILES,
    TARGET_CLASS,
    DatasetCamera,
    dataset_info,
)
from spotgrasp.perception.datasets.voc_dataset import VocDetection, collate
from spotgrasp.perception.detection.detector import Detector, load_model, resolve_weights
from spotgrasp.perception.detection.engine import predict, voc_metrics
from spotgrasp.perception.detection.metrics import iou_matrix, match
from spotgrasp.perception.detection.presets import eval_transforms
from spotgrasp.provenance import machine_info
from spotgrasp.sim.cameras import CAMERAS
from spotgrasp.stats import wilson_interval

matplotlib.use("Agg")
from matplotlib import pyplot as plt  # noqa: E402 - after choosing the headless backend

BIN_M = 0.5  # m: distance bins of the recall table
MIN_BIN_COUNT = 10  # bins with fewer bears do not count for the "recall >= 90 % out to" range
RECALL_GOAL = 0.9
DISTRACTOR_IOU = 0.3  # a false bear overlapping a distractor this much is "on a distractor"
BEAR_IOU = 0.1  # a false bear overlapping a true one this much is a loose box or a duplicate
FPS_FRAMES = 120  # timed frames (>= 100, issue 3), after a few warm-up ones
WARMUP_FRAMES = 5
TIMING_CAMERA: dict[DatasetCamera, str] = {"wrist": "wrist", "spot": "spot_left"}


def benchmark_detector(
    model: str | Path,
    dataset: Path,
    *,
    split: str = "test",
    score_threshold: float | None = None,
    progress: Callable[[int, int, dict], None] | None = None,
) -> dict:
    """All detection measurements of one model on one dataset split (JSON-able); recall,
    precision and false bears at `score_threshold` (None: the model's own operating point)."""
    detector = Detector.load(model, score_threshold=score_threshold)
    score_threshold = detector.score_threshold
    camera = detector.spec.camera
    data = VocDetection(
        dataset, split, grayscale=detector.spec.grayscale, transforms=eval_transforms()
    )
    network, _ = load_model(model)  # as training evaluates it: the whole precision-recall curve
    predictions = predict(network, DataLoader(data, batch_size=8, collate_fn=collate), progress)
    label = CLASSES.index(TARGET_CLASS) + 1
    hits, distances, per_image = [], [], []
    false_bears = on_bears = on_distractors = 0
    for boxes, scores, labels, target in zip(
        predictions.boxes, predictions.scores, predictions.labels, predictions.targets, strict=True
    ):
        mine = (labels == label) & (scores >= score_threshold)
        bears = target["labels"] == label
        result = match(
            boxes[mine], scores[mine], target["boxes"][bears], target["difficult"][bears]
        )
        keep = ~target["difficult"][bears]
        hits += list(result.hit_score[keep] >= 0)
        distances += list(target["distance"][bears][keep])
        wrong = ~result.true_positive & ~result.ignored
        false_bears += int(wrong.sum())
        wrong_boxes = boxes[mine][np.argsort(-scores[mine], kind="stable")][wrong]
        near_bear = _overlaps(wrong_boxes, target["boxes"][bears], BEAR_IOU)
        on_bears += int(near_bear.sum())
        near_other = _overlaps(wrong_boxes[~near_bear], target["boxes"][~bears], DISTRACTOR_IOU)
        on_distractors += int(near_other.sum())
        nearest = float(np.min(target["distance"][bears])) if bears.any() else None
        per_image.append((nearest, int(result.true_positive.sum()), int(wrong.sum())))
    table = _distance_table(np.array(hits, bool), np.array(distances, float), per_image)
    images = len(data)
    return {
        "camera": camera,
        "weights": str(resolve_weights(model)),
        "dataset": str(dataset),
        "dataset_info": dataset_info(dataset),
        "split": split,
        "images": images,
        "score_threshold": score_threshold,
        **voc_metrics(predictions, detector.spec.classes),
        "teddy_bear_instances": len(hits),
        "teddy_bear_recall": round(float(np.mean(hits)), 4) if hits else None,
        "recall_by_distance": table,
        "recall_90_out_to_m": _range_at_recall(table),
        "false_bears_per_100_images": round(100.0 * false_bears / max(images, 1), 2),
        "false_bears_on_bears_per_100_images": round(100.0 * on_bears / max(images, 1), 2),
        "false_bears_on_distractors_per_100_images": round(
            100.0 * on_distractors / max(images, 1), 2
        ),
        "false_bears_away_from_bears_per_100_images": round(
            100.0 * (false_bears - on_bears) / max(images, 1), 2
        ),
        "latency": _latency(detector, data, TIMING_CAMERA[camera]),
    }


def _overlaps(boxes: np.ndarray, others: np.ndarray, threshold: float) -> np.ndarray:
    """Which of `boxes` overlap any of `others` by at least `threshold` IoU."""
    if len(boxes) == 0 or len(others) == 0:
        return np.zeros(len(boxes), bool)
    return iou_matrix(boxes, others).max(axis=1) >= threshold


def _distance_table(hits: np.ndarray, distances: np.ndarray, per_image: list) -> list[dict]:
    """Recall per bin (over bears, with its 95% interval: bins hold tens of bears), precision per
    bin (over images whose nearest bear is in it)."""
    if len(distances) == 0:
        return []
    rows = []
    for start in np.arange(0.0, np.nanmax(distances) + BIN_M, BIN_M):
        inside = (distances >= start) & (distances < start + BIN_M)
        images = [p for p in per_image if p[0] is not None and start <= p[0] < start + BIN_M]
        tp, fp = sum(p[1] for p in images), sum(p[2] for p in images)
        if inside.sum() == 0:
            continue
        low, high = wilson_interval(int(hits[inside].sum()), int(inside.sum()))
        rows.append(
            {
                "from_m": round(float(start), 2),
                "to_m": round(float(start + BIN_M), 2),
                "bears": int(inside.sum()),
                "recall": round(float(hits[inside].mean()), 4),
                "recall_95": [round(low, 3), round(high, 3)],
                "precision": round(tp / (tp + fp), 4) if tp + fp else None,
            }
        )
    return rows


def _range_at_recall(table: list[dict]) -> float | None:
    """The farthest distance up to which every well-populated bin has recall >= 90 %."""
    reach = None
    for row in table:
        if row["bears"] < MIN_BIN_COUNT:
            continue
        if row["recall"] < RECALL_GOAL:
            break
        reach = row["to_m"]
    return reach


def _latency(detector: Detector, data: VocDetection, camera: str) -> dict:
    """Median wall time of `Detector.detect_raw` on raw-size images of `camera`."""
    spec = CAMERAS[camera]
    raw_size = (spec.image.width, spec.image.height)
    rotation = PROFILES[detector.spec.camera].upright
    undo = {cv2.ROTATE_90_CLOCKWISE: cv2.ROTATE_90_COUNTERCLOCKWISE}.get(rotation)
    times = []
    for i in range(WARMUP_FRAMES + FPS_FRAMES):
        image = data[i % len(data)][0].mul(255).byte().permute(1, 2, 0).numpy()
        image = image[:, :, 0] if image.shape[2] == 1 else image
        raw = image if undo is None else cv2.rotate(image, undo)
        raw = cv2.resize(raw, raw_size, interpolation=cv2.INTER_LINEAR)
        start = time.perf_counter()
        detector.detect_raw(raw, camera)
        if i >= WARMUP_FRAMES:
            times.append(time.perf_counter() - start)
    median = statistics.median(times)
    return {
        "frames": len(times),
        "raw_image": list(raw_size),
        "input_size": list(detector.spec.input_size),
        "median_ms": round(1000 * median, 2),
        "p90_ms": round(1000 * float(np.percentile(times, 90)), 2),
        "fps": round(1.0 / median, 1),
        "torch_threads": torch.get_num_threads(),
    }


def detection_table(results: list[dict]) -> str:
    """A short Markdown report: headline numbers, then recall/precision by distance."""
    lines = [
        "| camera | test images | mAP@0.5 | teddy AP@0.5 | recall >= 90 % out to | "
        "false bears / 100 img | of which away from every bear (on distractors) | "
        "FPS (median ms) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        lat = r["latency"]
        reach = "not reached" if r["recall_90_out_to_m"] is None else f"{r['recall_90_out_to_m']} m"
        lines.append(
            f"| {r['camera']} | {r['images']} | {r['map50']} | {r['ap50'][TARGET_CLASS]} | "
            f"{reach} | {r['false_bears_per_100_images']} | "
            f"{r['false_bears_away_from_bears_per_100_images']} "
            f"({r['false_bears_on_distractors_per_100_images']}) | "
            f"{lat['fps']} ({lat['median_ms']} ms) |"
        )
    for r in results:
        lines += [
            "",
            f"**{r['camera']}**: teddy_bear by distance from the camera "
            f"(score >= {r['score_threshold']}, IoU >= 0.5)",
            "",
            "| distance (m) | bears | recall (95% interval) | precision |",
            "|---|---|---|---|",
        ]
        lines += [
            f"| {row['from_m']:.1f}-{row['to_m']:.1f} | {row['bears']} | {row['recall']:.3f} "
            f"({row['recall_95'][0]:.2f}-{row['recall_95'][1]:.2f}) | "
            f"{'-' if row['precision'] is None else format(row['precision'], '.3f')} |"
            for row in r["recall_by_distance"]
        ]
    return "\n".join(lines)


def write_detection_report(results: list[dict], out: Path) -> list[Path]:
    """bench/results/detection.{json,md} and a recall-vs-distance plot (detection.png)."""
    report = {"machine": {**machine_info(), "torch": torch.__version__}, "results": results}
    info = report["machine"]
    header = (
        f"# Detection benchmark\n\nMachine: {info['cpus']} CPUs ({info['processor']}), load "
        f"{info['load_average_1min']} (1 min) at the end, torch {info['torch']}, commit "
        f"{info['commit']}, {info['date']}.\nHeld-out test sets rendered with seeds not used for "
        "training; latency includes resizing and the upright turn. False bears: teddy_bear boxes "
        "that match no bear; away from every bear: not a loose box or a duplicate on a real "
        f"bear (IoU < {BEAR_IOU}); on distractors: of those, on a labelled catalogue object "
        f"(IoU >= {DISTRACTOR_IOU}).\n\n"
    )
    paths = write_report(report, header + detection_table(results) + "\n", out, "detection")
    figure, axis = plt.subplots(figsize=(6, 3.5))
    for r in results:
        rows = r["recall_by_distance"]
        centres = [(row["from_m"] + row["to_m"]) / 2 for row in rows]
        axis.plot(centres, [row["recall"] for row in rows], marker="o", label=r["camera"])
    axis.axhline(RECALL_GOAL, color="grey", linestyle="--", linewidth=1)
    axis.set(xlabel="distance from camera (m)", ylabel="teddy_bear recall", ylim=(0, 1.02))
    axis.legend()
    figure.tight_layout()
    paths.append(save_figure(figure, out / "detection.png", dpi=100))
    plt.close(figure)
    return paths


def bench_detection(
    datasets: dict[DatasetCamera, Path],
    out: Path,
    *,
    models: dict[DatasetCamera, str | Path] | None = None,
    progress: Callable[[int, int, dict], None] | None = None,
) -> dict:
    """Benchmark each camera's model, at its own operating point, on its held-out dataset and
    write the report files."""
    models = models or {}
    results = [
        benchmark_detector(models.get(camera, camera), path, progress=progress)
        for camera, path in datasets.items()
    ]
    files = write_detection_report(results, out)
    return {"results": results, "files": [str(f) for f in files]}
