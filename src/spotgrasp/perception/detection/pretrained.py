"""torchvision's pretrained checkpoints (FACTS §8), read from files a user downloaded: the COCO
SSDLite320-MobileNetV3-Large detector, run as it is (`--model coco:FILE`) or fine-tuned, and the
ImageNet MobileNetV3-Large classifiers, whose backbone starts one of ours. Our detectors learn
from simulator renders only and find no bear in real photographs; COCO's saw real teddy bears.
Nothing here downloads: each enum member's `.url` says where a user gets its file.

Below detector.py: torchvision's network, reading and checking a checkpoint, and moving its
tensors into a network of ours, by module and state dict only.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import torch
from torch import Tensor, nn
from torchvision.models import mobilenet_v3_large
from torchvision.models.detection import (
    SSDLite320_MobileNet_V3_Large_Weights,
    ssdlite320_mobilenet_v3_large,
)
from torchvision.models.detection.ssd import SSD

from spotgrasp.config import ConfigError
from spotgrasp.perception.detection.backends import (
    DETECTIONS_PER_IMAGE,
    INPUT_MEAN,
    INPUT_STD,
    NMS_IOU,
    TOPK_CANDIDATES,
)

CheckpointKind = Literal["spotgrasp", "coco", "imagenet"]
COCO_PREFIX = "coco:"  # `--model coco:FILE`: torchvision's COCO checkpoint, run as it is
COCO_WEIGHTS = SSDLite320_MobileNet_V3_Large_Weights.COCO_V1
COCO_CHECKPOINT = f"torchvision's COCO SSDLite320 checkpoint ({COCO_WEIGHTS.url.rsplit('/', 1)[1]})"
IMAGENET_CHECKPOINT = (
    "an ImageNet MobileNetV3-Large checkpoint (MobileNet_V3_Large_Weights.IMAGENET1K_V1 or _V2)"
)
COCO_CATEGORIES: tuple[str, ...] = tuple(COCO_WEIGHTS.meta["categories"])  # 91, background first
OURS_IN_COCO = {"teddy_bear": "teddy bear", "mug": "cup"}  # our classes that COCO has
SSDLITE_INPUT = (320, 320)  # (width, height): torchvision's SSDLite320 squashes every image to it
# COCO's model reports boxes from this score. An estimate, not a calibration: its softmax spreads
# over 91 classes, so it scores an object lower than our 5-class models do, and 0.3 sits at the
# low end of their points (0.30 wrist, 0.35 Spot); to be calibrated on the real-photo dev set.
COCO_SCORE = 0.3
# An ImageNet backbone fixes the network's shape: MobileNetV3-Large at full width and full tail
# (our models: width 0.5, reduced tail), 3.27 M parameters against 0.59 M. It costs ~2x a frame:
# on one thread at the wrist's 512 x 288 input, batch norms folded, interleaved runs on the
# shared 2-core host (load 1-4) took 115-125 ms (10th percentile; medians 143-235) against the
# width-0.5 model's 54-60 (65-112) on 2026-12-22.
IMAGENET_BACKBONE = {"width_mult": 1.0, "reduced_tail": False}
# what each kind's keys begin with (ours: detector.MobileNetFeatures; COCO: torchvision's SSDLite)
KIND_PREFIXES: dict[CheckpointKind, str] = {
    "spotgrasp": "backbone.stages.",
    "coco": "backbone.features.",
    "imagenet": "features.",
}
STEP_COUNT = "num_batches_tracked"  # a batch norm's step count: not every checkpoint holds it


def coco_classes() -> tuple[str, ...]:
    """The COCO model's labels 1-90 as `Detector` reports them: ours where COCO has our class,
    COCO's own names (person, chair, 'N/A' for its unused ids, ...) for the rest."""
    renamed = {coco: ours for ours, coco in OURS_IN_COCO.items()}
    return tuple(renamed.get(name, name) for name in COCO_CATEGORIES[1:])


def build_ssdlite320(num_classes: int, channels: int = 3, *, score_thresh: float) -> SSD:
    """torchvision's SSDLite320 as its COCO checkpoint was built (width 1.0, reduced tail, its
    own batch norm settings), untrained; with one channel its stem reads gray. Our NMS and
    limits, so that its own forward agrees with `select_boxes`."""
    model = ssdlite320_mobilenet_v3_large(
        weights=None,
        weights_backbone=None,
        num_classes=num_classes,
        image_mean=[INPUT_MEAN] * channels,
        image_std=[INPUT_STD] * channels,
        score_thresh=score_thresh,
        nms_thresh=NMS_IOU,
        detections_per_img=DETECTIONS_PER_IMAGE,
        topk_candidates=TOPK_CANDIDATES,
    )
    if channels == 1:
        stem = model.backbone.features[0][0]
        stem[0] = nn.Conv2d(1, stem[0].out_channels, 3, stride=2, padding=1, bias=False)
    return model.to(memory_format=torch.channels_last)


def read_checkpoint(path: Path) -> dict[str, Tensor]:
    """A state dict (`torch.load(..., weights_only=True)`); anything else is a one-line error."""
    if not path.is_file():
        raise ConfigError(f"{path}: no detector weights or checkpoint file here")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:  # on other bytes, the unpickler raises whatever it trips on
        reason = (str(error).strip().splitlines() or [""])[0][:120]
        raise ConfigError(
            f"{path}: not a PyTorch state dict ({type(error).__name__}: {reason})"
        ) from None
    if not (
        isinstance(state, dict)
        and state
        and all(isinstance(k, str) and isinstance(v, Tensor) for k, v in state.items())
    ):
        raise ConfigError(f"{path}: not a state dict (parameter names to tensors)")
    return state


def checkpoint_kind(state: dict[str, Tensor], source: Path) -> CheckpointKind:
    """Whose checkpoint this is, by its keys."""
    for kind, prefix in KIND_PREFIXES.items():
        if any(key.startswith(prefix) for key in state):
            return kind
    raise ConfigError(
        f"{source}: neither spotgrasp weights, a COCO SSDLite320 checkpoint nor an ImageNet "
        f"MobileNetV3-Large one (its first key is {next(iter(state))})"
    )


def check_state(
    state: dict[str, Tensor], expected: dict[str, Tensor], source: Path, what: str
) -> None:
    """A one-line error unless `state` has `expected`'s keys and shapes."""
    have, want = (
        {k: tuple(v.shape) for k, v in d.items() if not k.endswith(STEP_COUNT)}
        for d in (state, expected)
    )
    missing, unexpected = sorted(want.keys() - have.keys()), sorted(have.keys() - want.keys())
    wrong = [k for k in want if k in have and have[k] != want[k]]
    problems = []
    if missing:
        problems.append(f"{len(missing)} of its keys missing ({missing[0]}, ...)")
    if unexpected:
        problems.append(f"{len(unexpected)} unexpected keys ({unexpected[0]}, ...)")
    if wrong:
        key = wrong[0]
        problems.append(
            f"{len(wrong)} shapes differ ({key} is {_shape(have[key])} in the file, "
            f"{_shape(want[key])} expected)"
        )
    if problems:
        raise ConfigError(f"{source}: not {what}: {'; '.join(problems)}")


def load_coco(path: Path, *, score_thresh: float) -> tuple[SSD, dict]:
    """COCO's detector from its checkpoint, checked key by key first, and what `ModelSpec`
    records of it: a colour model ("wrist": export-detector checks it on the wrist's sample
    images) with `coco_classes()`, reporting boxes from COCO_SCORE."""
    state = read_checkpoint(path)
    model = build_ssdlite320(len(COCO_CATEGORIES), score_thresh=score_thresh)
    check_state(state, model.state_dict(), path, COCO_CHECKPOINT)
    model.load_state_dict({**model.state_dict(), **state})
    spec = {
        "camera": "wrist",
        "input_size": SSDLITE_INPUT,
        "grayscale": False,
        "classes": coco_classes(),
        "width_mult": 1.0,
        "layout": "ssdlite320",
        "anchor_sizes": (),
        "score_threshold": COCO_SCORE,
        "extra": {"source": str(path)},
    }
    return model.eval(), spec


def read_init(path: Path) -> tuple[CheckpointKind, dict[str, Tensor]]:
    """A checkpoint to fine-tune from: its kind, by its keys, and its tensors, checked against
    that kind's network (ours are checked as they load, against their sidecar's)."""
    state = read_checkpoint(path)
    kind = checkpoint_kind(state, path)
    if kind == "coco":
        reference = build_ssdlite320(len(COCO_CATEGORIES), score_thresh=0.0).state_dict()
        check_state(state, reference, path, COCO_CHECKPOINT)
    elif kind == "imagenet":
        reference = mobilenet_v3_large(weights=None, **IMAGENET_BACKBONE).state_dict()
        check_state(state, reference, path, IMAGENET_CHECKPOINT)
    return kind, state


def coco_into(model: SSD, state: dict[str, Tensor], classes: tuple[str, ...]) -> None:
    """Start a fine-tune of `model` (`build_ssdlite320` for `classes`) from COCO's detector (as
    `read_init` checked it): every tensor as it is but the class layers', whose rows for the
    background and for our classes that COCO has (teddy bear, cup) are copied; our other
    classes' rows keep their fresh init."""
    rows = [0] + [
        COCO_CATEGORIES.index(OURS_IN_COCO[c]) if c in OURS_IN_COCO else None for c in classes
    ]
    own = model.state_dict()
    moved = {}
    for key, value in state.items():
        if key.startswith("head.classification_head.") and value.shape != own[key].shape:
            moved[key] = _class_rows(value, own[key], rows)
        else:
            moved[key] = _fit(value, own[key])
    model.load_state_dict({**own, **moved})


def imagenet_into(model: SSD, state: dict[str, Tensor]) -> None:
    """An ImageNet classifier's `features` (as `read_init` checked them) into the backbone of
    our network at IMAGENET_BACKBONE; its extra blocks and head keep their fresh init. The
    stages hold the classifier's feature modules in their order: the tensors pair up in order."""
    own = model.state_dict()
    theirs = [k for k in state if k.startswith("features.") and not k.endswith(STEP_COUNT)]
    mine = [
        k for k in own if k.startswith(KIND_PREFIXES["spotgrasp"]) and not k.endswith(STEP_COUNT)
    ]
    moved = {ours: _fit(state[key], own[ours]) for key, ours in zip(theirs, mine, strict=True)}
    model.load_state_dict({**own, **moved})


def _fit(value: Tensor, own: Tensor) -> Tensor:
    """`value` for a tensor shaped as `own`: a gray model's stem reads gray as the colour one
    reads (g, g, g), so its filters are the colour ones summed over the channels."""
    if value.shape == own.shape:
        return value
    if value.ndim == 4 and value.shape[1] == 3 and own.shape[1] == 1:
        return value.sum(dim=1, keepdim=True)
    raise ValueError(f"a {_shape(value.shape)} tensor cannot start a {_shape(own.shape)} one")


def _class_rows(theirs: Tensor, own: Tensor, rows: list[int | None]) -> Tensor:
    """A class layer's output channels run anchor by anchor, classes within: copy COCO's row
    `rows[j]` into our class j for every anchor (None: keep ours)."""
    out = own.clone()
    coco, ours = len(COCO_CATEGORIES), len(rows)
    for anchor in range(theirs.shape[0] // coco):
        for j, row in enumerate(rows):
            if row is not None:
                out[anchor * ours + j] = theirs[anchor * coco + row]
    return out


def _shape(shape) -> str:
    return " x ".join(map(str, shape))
