"""`train-detector`: train one detector from scratch (or fine-tune, `init`: weights of ours, or
torchvision's COCO detector or ImageNet backbone, perception/detection/pretrained.py) on
VOC datasets (their splits joined), with warm-up and a cosine schedule, a full checkpoint every
epoch (`resume`), per-epoch VOC mAP on the val split, and the best weights so far (by teddy_bear
AP@0.5 on val: the bear is what the robot looks for) always on disk with their sidecar and
training curve. What is evaluated and shipped is an exponential moving average of the weights:
from scratch, the raw weights' val AP swings by +-0.2 from one epoch to the next (measured on the
first shipped models), the average's much less."""

from __future__ import annotations

import json
import logging
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import matplotlib
import torch
from torch import Tensor
from torch.optim.swa_utils import AveragedModel
from torch.utils.data import DataLoader
from torchvision.models.detection.ssd import SSD

from spotgrasp.config import ConfigError
from spotgrasp.files import save_figure
from spotgrasp.perception.datasets.data import (
    PROFILES,
    TARGET_CLASS,
    DatasetCamera,
    dataset_info,
)
from spotgrasp.perception.datasets.voc_dataset import VocDetection, collate
from spotgrasp.perception.detection.detector import (
    SHIPPED_MODELS,
    ModelSpec,
    build_model,
    load_model,
    resolve_weights,
    save_weights,
    write_sidecar,
)
from spotgrasp.perception.detection.engine import Progress, evaluate, train_one_epoch
from spotgrasp.perception.detection.presets import Preset, eval_transforms, train_transforms
from spotgrasp.perception.detection.pretrained import (
    COCO_PREFIX,
    IMAGENET_BACKBONE,
    SSDLITE_INPUT,
    coco_into,
    imagenet_into,
    read_init,
)
from spotgrasp.provenance import git_commit

matplotlib.use("Agg")
from matplotlib import pyplot as plt  # noqa: E402 - after choosing the headless backend

log = logging.getLogger(__name__)

# training crops (height, width) at the input's pixel scale: ~2/3 of the wrist image's pixels,
# ~1/4 of Spot's full 640 x 480 (the crop its fine-tune there was measured with)
CROP_SIZES: dict[DatasetCamera, tuple[int, int]] = {"wrist": (256, 384), "spot": (320, 256)}
FINAL_LR_SHARE = 0.02  # the cosine schedule ends at 2 % of the peak learning rate
EMA_DECAY = 0.997  # weight average with a half-life of ~230 steps (~3 epochs of 1350 images)
EMA_RAMP = 10  # early steps weigh more: decay = min(EMA_DECAY, (1 + n) / (EMA_RAMP + n))


@dataclass(frozen=True)
class TrainConfig:
    datasets: tuple[Path, ...]  # train and val are the union of their splits
    camera: DatasetCamera
    out: Path  # weights file (.pt); the JSON sidecar and the curve PNG go beside it
    epochs: int = 10
    batch_size: int = 16
    lr: float = 3e-3  # AdamW peak
    weight_decay: float = 1e-4
    warmup_steps: int = 100
    preset: Preset = "full"
    seed: int = 0
    workers: int = 0
    threads: int | None = None
    max_steps: int | None = None  # per epoch; for smoke tests
    resume: bool = False
    eval_only: bool = False
    calibrate: bool = False  # evaluate only, and make the val operating point the weights' own
    score_threshold: float | None = None  # with calibrate: this score, not val's F2 point
    init: Path | None = None  # start from these weights (`initial_model`), a schedule of its own
    checkpoint_dir: Path = Path("runs/detector")  # git-ignored; one full checkpoint per model

    @property
    def checkpoint(self) -> Path:
        return self.checkpoint_dir / f"{self.out.stem}.checkpoint.pt"


def train_detector(
    config: TrainConfig,
    *,
    progress: Progress | None = None,
    on_epoch: Callable[[dict], None] | None = None,
) -> dict:
    """Train (or with `eval_only`, evaluate) a detector; returns a JSON-able summary."""
    if config.threads:
        torch.set_num_threads(config.threads)
    torch.manual_seed(config.seed)
    profile = PROFILES[config.camera]
    val = VocDetection(
        config.datasets, "val", grayscale=profile.grayscale, transforms=eval_transforms()
    )
    val_loader = DataLoader(val, batch_size=config.batch_size, collate_fn=collate)
    if config.eval_only or config.calibrate:
        model, spec = load_model(config.out)
        metrics = evaluate(model, val_loader, spec.classes, progress)
        summary = {"weights": str(config.out), "val": metrics}
        if config.calibrate:
            sidecar, summary["score_threshold"] = _calibrate(spec, config, metrics)
            summary["sidecar"] = str(sidecar)
        return summary
    train = VocDetection(
        config.datasets,
        "train",
        grayscale=profile.grayscale,
        transforms=train_transforms(
            config.preset, crop_size=CROP_SIZES[config.camera], grayscale=profile.grayscale
        ),
    )
    if len(train) < config.batch_size:
        raise ConfigError(f"{_names(config)}: {len(train)} training images < batch size")
    loader = DataLoader(
        train,
        batch_size=config.batch_size,
        shuffle=True,
        drop_last=True,
        num_workers=config.workers,
        collate_fn=collate,
        generator=torch.Generator().manual_seed(config.seed),
    )
    steps_per_epoch = min(len(loader), config.max_steps or len(loader))
    # built for the images it learns from, so weights trained before a profile's input size
    # changed are reproduced from a dataset rendered at the old size (`dataset generate --size`)
    spec = ModelSpec.for_camera(config.camera, train.image_size)
    state = _resume_state(config) if config.resume else None
    if state is not None and "spec" in state:  # a fine-tune's network may not be the camera's
        spec = ModelSpec.from_json(json.loads(state["spec"]))
    if config.init is not None and state is None:
        model, spec = initial_model(config.init, spec)
    else:
        model = build_model(spec)
    optimizer = torch.optim.AdamW(model.parameters(), config.lr, weight_decay=config.weight_decay)
    total = steps_per_epoch * config.epochs
    scheduler = torch.optim.lr_scheduler.LambdaLR(
        optimizer, lambda step: _lr_share(step, config.warmup_steps, total)
    )
    ema = AveragedModel(model, avg_fn=_ema_step, use_buffers=True)
    config.out.parent.mkdir(parents=True, exist_ok=True)
    config.checkpoint_dir.mkdir(parents=True, exist_ok=True)
    history: list[dict] = []
    start_epoch, best = 0, -1.0
    if state is not None:
        model.load_state_dict(state["model"])
        ema.load_state_dict(state["ema"])
        optimizer.load_state_dict(state["optimizer"])
        scheduler.load_state_dict(state["scheduler"])
        start_epoch, history = state["epoch"] + 1, json.loads(state["history"])
        best = max((_score(h) for h in history), default=-1.0)
        log.info("resumed from %s at epoch %d", config.checkpoint, start_epoch)
        if start_epoch >= config.epochs:
            raise ConfigError(f"{config.checkpoint}: already trained for {config.epochs} epochs")
    for epoch in range(start_epoch, config.epochs):
        started = time.perf_counter()
        losses = train_one_epoch(
            model,
            optimizer,
            loader,
            scheduler,
            ema=ema,
            max_steps=config.max_steps,
            progress=progress,
        )
        metrics = evaluate(ema.module, val_loader, spec.classes)
        record = {
            "epoch": epoch,
            "losses": {k: round(v, 4) for k, v in losses.items()},
            "val": metrics,
            "lr": optimizer.param_groups[0]["lr"],
            "wall_time_s": round(time.perf_counter() - started, 1),
        }
        history.append(record)
        log.info("epoch %d: loss %.4f, val mAP@0.5 %s", epoch, losses["loss"], metrics["map50"])
        torch.save(
            {
                "model": model.state_dict(),
                "ema": ema.state_dict(),
                "optimizer": optimizer.state_dict(),
                "scheduler": scheduler.state_dict(),
                "epoch": epoch,
                "history": json.dumps(history),
                "spec": json.dumps(spec.to_json()),
            },
            config.checkpoint,
        )
        if _score(record) > best:
            best = _score(record)
            _save(ema.module, spec, config, history)
        if on_epoch is not None:
            on_epoch(record)
    return {
        "weights": str(config.out),
        "sidecar": str(config.out.with_suffix(".json")),
        "curve": str(config.out.with_suffix(".png")),
        "best_val_teddy_ap50": best,
        "history": history,
    }


def resolve_init(init: str) -> Path:
    """`--init`: `wrist`, `spot`, `photo` or a file, weights of ours or a torchvision checkpoint
    (`coco:` before its name allowed, not needed), checked before training starts (`read_init`)."""
    if init in SHIPPED_MODELS:
        return resolve_weights(init)
    path = Path(init.removeprefix(COCO_PREFIX))
    kind, _ = read_init(path)
    return resolve_weights(path) if kind == "spotgrasp" else path


def initial_model(weights: Path, spec: ModelSpec) -> tuple[SSD, ModelSpec]:
    """The network to fine-tune from `weights`, of the kind its keys tell, and its spec (for
    `spec`'s camera and classes):
    - ours: built as they were (their input size may differ: the anchors are in pixels);
    - torchvision's COCO detector: its layout (anchors, extras, 320 x 320 input), backbone and
      head; of the class layers, the rows of background, teddy bear and cup (`coco_into`);
    - an ImageNet MobileNetV3-Large: its backbone, in our layout at its width (IMAGENET_BACKBONE).
    """
    kind, state = read_init(weights)
    init = {"init": {"file": str(weights), "kind": kind}}
    if kind == "spotgrasp":
        trained_model, trained = load_model(weights)
        built = ("camera", "grayscale", "classes")
        differ = [key for key in built if getattr(trained, key) != getattr(spec, key)]
        if differ:
            differ_text = ", ".join(differ)
            raise ConfigError(
                f"{weights}: not a {spec.camera} detector like this one ({differ_text} differ)"
            )
        size = trained.input_size if trained.layout == "ssdlite320" else spec.input_size
        spec = replace(trained, input_size=size, extra=init)
    elif kind == "coco":
        coco = {"width_mult": 1.0, "layout": "ssdlite320", "anchor_sizes": ()}
        spec = replace(spec, input_size=SSDLITE_INPUT, **coco, extra=init)
    else:
        spec = replace(spec, **IMAGENET_BACKBONE, extra=init)
    model = build_model(spec)
    if kind == "spotgrasp":
        model.load_state_dict(trained_model.state_dict())
    elif kind == "coco":
        coco_into(model, state, spec.classes)
    else:
        imagenet_into(model, state)
    return model, spec


def _resume_state(config: TrainConfig) -> dict:
    if not config.checkpoint.is_file():
        raise ConfigError(f"{config.checkpoint}: no checkpoint to resume from")
    return torch.load(config.checkpoint, map_location="cpu", weights_only=True)


def _calibrate(spec: ModelSpec, config: TrainConfig, val: dict) -> tuple[Path, float]:
    """Set trained weights' operating point from `val` (after the rule that picks it changed,
    say), keeping their training record and noting where the new point came from. A score
    given in the config wins over val's F2 point (kept in the record beside it): F2 ignores
    false bears on distractors, which have a goal of their own. The sidecar and the score."""
    operating = val["operating_point"]
    if operating is None:
        raise ConfigError(f"{_names(config)}: no {TARGET_CLASS} in the val split to calibrate on")
    score = operating["score"] if config.score_threshold is None else config.score_threshold
    calibration = {
        "datasets": [str(d) for d in config.datasets],
        "operating_point": operating,
        "score_threshold": score,
        "commit": git_commit(),
    }
    extra = {**spec.extra, "calibration": calibration}
    return write_sidecar(replace(spec, score_threshold=score, extra=extra), config.out), score


def _names(config: TrainConfig) -> str:
    return " + ".join(map(str, config.datasets))


def _score(record: dict) -> float:
    """What picks the weights to keep: the target class's AP on the val split."""
    return record["val"]["ap50"][TARGET_CLASS] or 0.0


def _ema_step(average: Tensor, current: Tensor, count: Tensor | int) -> Tensor:
    decay = min(EMA_DECAY, (1 + int(count)) / (EMA_RAMP + int(count)))
    return decay * average + (1 - decay) * current


def _lr_share(step: int, warmup: int, total: int) -> float:
    """Linear warm-up, then cosine decay to FINAL_LR_SHARE of the peak."""
    if step < warmup:
        return (step + 1) / warmup
    progress = min(1.0, (step - warmup) / max(1, total - warmup))
    return FINAL_LR_SHARE + (1 - FINAL_LR_SHARE) * 0.5 * (1 + math.cos(math.pi * progress))


def _save(model, spec: ModelSpec, config: TrainConfig, history: list[dict]) -> None:
    """Weights, sidecar (classes, input size, data, seed, metrics, commit) and the curve PNG."""
    best = max(history, key=_score)
    extra = {
        **spec.extra,  # where a fine-tune started
        "datasets": [str(d) for d in config.datasets],
        "dataset_info": [dataset_info(d) for d in config.datasets],
        "train": json.loads(json.dumps(asdict(config), default=str)),
        "best_epoch": best["epoch"],
        "val_metrics": best["val"],
        "train_wall_time_s": round(sum(h["wall_time_s"] for h in history), 1),
        "commit": git_commit(),
        "history": history,
    }
    operating = best["val"]["operating_point"]
    threshold = operating["score"] if operating else spec.score_threshold
    shipped = replace(spec, score_threshold=threshold, extra=extra)
    save_weights(model, shipped, config.out)
    figure, (ax_loss, ax_map) = plt.subplots(1, 2, figsize=(9, 3.5))
    epochs = [h["epoch"] for h in history]
    for key in ("loss", "classification", "bbox_regression"):
        ax_loss.plot(epochs, [h["losses"][key] for h in history], marker="o", label=key)
    ax_loss.set(xlabel="epoch", ylabel="training loss", title=f"{spec.camera} detector")
    ax_loss.legend()
    ax_map.plot(epochs, [h["val"]["map50"] for h in history], marker="o", label="mAP@0.5")
    ax_map.plot(
        epochs, [h["val"]["ap50"]["teddy_bear"] for h in history], marker="s", label="teddy_bear"
    )
    ax_map.set(xlabel="epoch", ylabel="val AP@0.5", ylim=(0, 1))
    ax_map.legend()
    figure.tight_layout()
    save_figure(figure, config.out.with_suffix(".png"), dpi=100)
    plt.close(figure)
