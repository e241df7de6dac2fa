"""One training epoch and one evaluation pass, free of orchestration (torchvision references'
engine.py): no files, no schedules beyond the per-step scheduler they are handed."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn
from torch.optim.swa_utils import AveragedModel

from spotgrasp.perception.datasets.data import TARGET_CLASS
from spotgrasp.perception.detection.metrics import ClassAccumulator, match

Progress = Callable[[int, int, dict[str, float]], None]  # (step, steps, running losses)


class NonFiniteLoss(RuntimeError):
    """Training diverged: a loss became NaN or infinite."""


def train_one_epoch(
    model: nn.Module,
    optimizer: torch.optim.Optimizer,
    loader: Iterable,
    scheduler: torch.optim.lr_scheduler.LRScheduler | None = None,
    *,
    ema: AveragedModel | None = None,
    max_steps: int | None = None,
    progress: Progress | None = None,
) -> dict[str, float]:
    """Mean of each loss over the epoch; stops at the first non-finite loss. `ema`, if given,
    follows the weights after every step."""
    model.train()
    totals: dict[str, float] = {}
    steps = min(len(loader), max_steps or len(loader))  # type: ignore[arg-type]
    for step, (images, targets) in enumerate(loader, start=1):
        targets = [{k: t[k] for k in ("boxes", "labels")} for t in targets]
        losses = model(list(images), targets)
        loss = sum(losses.values())
        if not math.isfinite(loss.item()):
            raise NonFiniteLoss(
                f"non-finite loss at step {step}: "
                + ", ".join(f"{k}={float(v):.4g}" for k, v in losses.items())
            )
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        if ema is not None:
            ema.update_parameters(model)
        if scheduler is not None:
            scheduler.step()
        for key, value in {**losses, "loss": loss}.items():
            totals[key] = totals.get(key, 0.0) + value.item()
        if progress is not None:
            progress(step, steps, {k: v / step for k, v in totals.items()})
        if step >= steps:
            break
    return {k: v / max(steps, 1) for k, v in totals.items()}


@dataclass
class Predictions:
    """Per image: the model's boxes, scores and labels, and the ground truth beside them."""

    boxes: list[np.ndarray]
    scores: list[np.ndarray]
    labels: list[np.ndarray]
    targets: list[dict[str, np.ndarray]]  # boxes, labels, difficult, distance


@torch.inference_mode()
def predict(model: nn.Module, loader: Iterable, progress: Progress | None = None) -> Predictions:
    """Run the model over a loader (eval mode), keeping everything for the metrics."""
    model.eval()
    out = Predictions([], [], [], [])
    steps = len(loader)  # type: ignore[arg-type]
    for step, (images, targets) in enumerate(loader, start=1):
        for result, target in zip(model(list(images)), targets, strict=True):
            out.boxes.append(result["boxes"].numpy())
            out.scores.append(result["scores"].numpy())
            out.labels.append(result["labels"].numpy())
            out.targets.append({k: np.asarray(v) for k, v in target.items()})
        if progress is not None:
            progress(step, steps, {})
    return out


def voc_metrics(predictions: Predictions, classes: tuple[str, ...]) -> dict:
    """VOC AP@0.5 per class, their mean over the classes that occur, and the target class's
    operating point (`ClassAccumulator.operating_point`)."""
    ap, operating_point = {}, None
    for index, name in enumerate(classes, start=1):
        acc = ClassAccumulator()
        for boxes, scores, labels, target in zip(
            predictions.boxes,
            predictions.scores,
            predictions.labels,
            predictions.targets,
            strict=True,
        ):
            mine, theirs = labels == index, target["labels"] == index
            acc.add(
                match(
                    boxes[mine], scores[mine], target["boxes"][theirs], target["difficult"][theirs]
                )
            )
        ap[name] = acc.average_precision()
        if name == TARGET_CLASS:
            operating_point = acc.operating_point()
    present = [v for v in ap.values() if not math.isnan(v)]
    return {
        "ap50": {k: (None if math.isnan(v) else round(v, 4)) for k, v in ap.items()},
        "map50": round(float(np.mean(present)), 4) if present else None,
        "operating_point": operating_point,
    }


def evaluate(
    model: nn.Module,
    loader: Iterable,
    classes: tuple[str, ...],
    progress: Progress | None = None,
) -> dict:
    """VOC mAP@0.5 of a model on a loader."""
    return voc_metrics(predict(model, loader, progress), classes)
