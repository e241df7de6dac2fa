"""The two detectors: SSDLite heads on a MobileNetV3 backbone, trained from scratch on our data.

torchvision's SSDLite320 taps strides 16 and 32 with anchors scaled to a square 320 px input; a
bear 5 m from the wrist camera is ~25 px in our 512 x 288 input, so we also tap stride 8 and lay
anchors out in pixels (square in pixels whatever the input's shape, and the same on training
crops as on whole images). Weights are a plain state dict (`torch.load(..., weights_only=True)`)
beside a JSON sidecar that holds everything needed to rebuild the model.

Beside them, torchvision's own SSDLite320 (layout `ssdlite320`): its COCO checkpoint run as it
is (`coco:FILE`, perception/detection/pretrained.py) or fine-tuned from it for our classes.

`Detector` runs the network as an `SSDGraph` (backbone, head and box decoding: the graph
`export-detector` writes as ONNX) through a backend, PyTorch or onnxruntime, and post-processes
either backend's outputs the same way (`select_boxes`).
"""

from __future__ import annotations

import json
from collections import OrderedDict
from dataclasses import asdict, dataclass, field
from functools import partial
from importlib import resources
from pathlib import Path
from typing import Literal

import cv2
import numpy as np
import torch
from torch import Tensor, nn
from torchvision.models import mobilenet_v3_large
from torchvision.models.detection.anchor_utils import DefaultBoxGenerator
from torchvision.models.detection.image_list import ImageList
from torchvision.models.detection.ssd import SSD
from torchvision.models.detection.ssdlite import SSDLiteHead, _extra_block, _normal_init
from torchvision.ops import batched_nms

from spotgrasp.config import ConfigError
from spotgrasp.files import write_text, write_whole
from spotgrasp.perception.datasets.data import CLASSES, PROFILES, DatasetCamera, profile_of
from spotgrasp.perception.detection.backends import (
    DETECTIONS_PER_IMAGE,
    INPUT_MEAN,
    INPUT_STD,
    NMS_IOU,
    SPEC_KEY,
    TOPK_CANDIDATES,
    Backend,
    OnnxBackend,
    TorchBackend,
    prepare_input,
    select_boxes,
)
from spotgrasp.perception.detection.pretrained import (
    COCO_PREFIX,
    COCO_WEIGHTS,
    build_ssdlite320,
    load_coco,
)
from spotgrasp.perception.types import SEARCH_ZOOM, Detection
from spotgrasp.sim.cameras import CameraFrame

WEIGHTS_DIR = Path(str(resources.files("spotgrasp"))).parents[1] / "weights"
# The model for photographs from a real camera (`detect --image`'s default): the wrist network
# fine-tuned on real photos and on objects pasted onto them. The simulated cameras keep their own
# models, the ones every sealed benchmark ran (docs/perception.md, Real photographs).
PHOTO_MODEL = "photo"
SHIPPED_MODELS = (*PROFILES, PHOTO_MODEL)  # names of the weights under weights/
WIDTH_MULT = 0.5  # MobileNetV3-Large at half width: ~30 FPS on 2 CPU cores at 512 x 288
# anchor sizes (px) for the stride 8, 16, 32, 64 and 128 maps: a 10 px far bear to a full view
ANCHOR_SIZES = (12.0, 32.0, 72.0, 150.0, 280.0, 400.0)
ASPECT_RATIOS = (2.0,)  # plus their inverses: bears stand, ducks and boxes lie
EXTRA_CHANNELS = (256, 128)  # two extra SSDLite blocks after the backbone: strides 64, 128
BN = partial(nn.BatchNorm2d, eps=0.001, momentum=0.03)  # torchvision SSDLite's settings
INFERENCE_THREADS = 1
DEFAULT_SCORE = 0.5  # `Detector`'s threshold for weights whose sidecar names none
EVAL_SCORE = 0.01  # the model keeps low scores too, for precision-recall curves
ONNX_SUFFIX = ".onnx"
# A search also runs the model on 3 x 3 half-size tiles at quarter strides: each tile reaches the
# model at twice the full frame's pixel scale, so a far bear is seen as at half its distance.
SEARCH_GRID = 3
TILE_EDGE_PX = 2.0  # a tile's box this close to a cut (not the image's edge) is a cut-off view
Layout = Literal["spotgrasp", "ssdlite320"]  # ours (below), or torchvision's SSDLite320


@dataclass(frozen=True)
class ModelSpec:
    """What the sidecar records: enough to rebuild the network and feed it."""

    camera: DatasetCamera
    input_size: tuple[int, int]  # (width, height)
    grayscale: bool
    classes: tuple[str, ...] = CLASSES
    width_mult: float = WIDTH_MULT
    reduced_tail: bool = True  # MobileNetV3's last blocks at half width (an ImageNet one: full)
    layout: Layout = "spotgrasp"  # ssdlite320: torchvision's anchors and extras, 320 x 320 input
    anchor_sizes: tuple[float, ...] = ANCHOR_SIZES
    # `Detector` reports boxes from this score: the best teddy_bear F2 on the training val split
    score_threshold: float = DEFAULT_SCORE
    extra: dict = field(default_factory=dict)  # training record: dataset, seed, metrics, commit

    @classmethod
    def for_camera(
        cls, camera: DatasetCamera, input_size: tuple[int, int] | None = None
    ) -> ModelSpec:
        """The camera's network, at its profile's input size unless told another."""
        profile = PROFILES[camera]
        return cls(camera, input_size or profile.input_size, profile.grayscale)

    @property
    def channels(self) -> int:
        """What the network's input holds: 1 (gray) or 3 (RGB)."""
        return 1 if self.grayscale else 3

    def to_json(self) -> dict:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict) -> ModelSpec:
        data = dict(data)
        for key in ("input_size", "classes", "anchor_sizes"):
            data[key] = tuple(data[key])
        return cls(**data)


class PixelBoxGenerator(DefaultBoxGenerator):
    """SSD default boxes with sizes in pixels: level k has squares of s_k and sqrt(s_k s_k+1)
    and s_k at each aspect ratio, centred on the map's cells."""

    def __init__(self, sizes: tuple[float, ...], aspect_ratios: tuple[float, ...]):
        super().__init__([list(aspect_ratios)] * (len(sizes) - 1))
        wh = []
        for k in range(len(sizes) - 1):
            pairs = [(sizes[k], sizes[k]), ((sizes[k] * sizes[k + 1]) ** 0.5,) * 2]
            for ratio in aspect_ratios:
                pairs += [(sizes[k] * ratio**0.5, sizes[k] / ratio**0.5)]
                pairs += [(sizes[k] / ratio**0.5, sizes[k] * ratio**0.5)]
            wh.append(torch.tensor(pairs))
        self.pixel_wh = wh

    def forward(self, image_list: ImageList, feature_maps: list[Tensor]) -> list[Tensor]:
        height, width = image_list.tensors.shape[-2:]
        levels = []
        for wh, fmap in zip(self.pixel_wh, feature_maps, strict=True):
            rows, cols = fmap.shape[-2:]
            ys = (torch.arange(rows, dtype=torch.float32) + 0.5) * (height / rows)
            xs = (torch.arange(cols, dtype=torch.float32) + 0.5) * (width / cols)
            cy, cx = torch.meshgrid(ys, xs, indexing="ij")
            centres = torch.stack([cx, cy], dim=-1).reshape(-1, 1, 2)
            half = wh.reshape(1, -1, 2) / 2.0
            levels.append(torch.cat([centres - half, centres + half], dim=-1).reshape(-1, 4))
        boxes = torch.cat(levels).to(feature_maps[0].device, feature_maps[0].dtype)
        return [boxes] * len(image_list.image_sizes)


class MobileNetFeatures(nn.Module):
    """MobileNetV3 cut at the expansions before its stride-16 and stride-32 blocks (as SSDLite
    does at C4), its last layer, and extra blocks: five maps, strides 8 to 128."""

    def __init__(self, backbone: nn.Sequential):
        super().__init__()
        taps = [i for i, block in enumerate(backbone) if getattr(block, "_is_cn", False)][-2:]
        stages, start, tail = [], 0, []
        for tap in taps:
            stages.append(nn.Sequential(*tail, *backbone[start:tap], backbone[tap].block[0]))
            tail, start = [backbone[tap].block[1:]], tap + 1
        stages.append(nn.Sequential(*tail, *backbone[start:]))
        self.stages = nn.ModuleList(stages)
        channels, extra = backbone[-1].out_channels, []
        for out in EXTRA_CHANNELS:
            extra.append(_extra_block(channels, out, BN))
            channels = out
        self.extra = nn.ModuleList(extra)
        _normal_init(self.extra)

    def forward(self, x: Tensor) -> dict[str, Tensor]:
        out = []
        for block in [*self.stages, *self.extra]:
            x = block(x)
            out.append(x)
        return OrderedDict((str(i), v) for i, v in enumerate(out))


def build_model(spec: ModelSpec, *, score_thresh: float = EVAL_SCORE) -> SSD:
    """An untrained SSDLite detector for `spec` (no weights are ever downloaded)."""
    if spec.layout == "ssdlite320":
        return build_ssdlite320(len(spec.classes) + 1, spec.channels, score_thresh=score_thresh)
    backbone = mobilenet_v3_large(
        weights=None, width_mult=spec.width_mult, reduced_tail=spec.reduced_tail, norm_layer=BN
    )
    _normal_init(backbone)
    features = backbone.features
    if spec.grayscale:
        stem = features[0][0]
        features[0][0] = nn.Conv2d(1, stem.out_channels, 3, stride=2, padding=1, bias=False)
    extractor = MobileNetFeatures(features)
    anchors = PixelBoxGenerator(spec.anchor_sizes, ASPECT_RATIOS)
    width, height = spec.input_size
    with torch.no_grad():
        probe = extractor.eval()(torch.zeros(1, spec.channels, height, width))
    channels = [f.shape[1] for f in probe.values()]
    extractor.train()
    num_classes = len(spec.classes) + 1
    model = SSD(
        extractor,
        anchors,
        (width, height),
        num_classes,
        head=SSDLiteHead(channels, anchors.num_anchors_per_location(), num_classes, BN),
        image_mean=[INPUT_MEAN] * spec.channels,
        image_std=[INPUT_STD] * spec.channels,
        score_thresh=score_thresh,
        nms_thresh=NMS_IOU,
        detections_per_img=DETECTIONS_PER_IMAGE,
        topk_candidates=TOPK_CANDIDATES,
        _skip_resize=True,  # training crops stay at their pixel scale
    )
    return model.to(memory_format=torch.channels_last)  # ~1.5x faster on CPU (measured)


def save_weights(model: nn.Module, spec: ModelSpec, path: Path) -> Path:
    """Write the state dict and its JSON sidecar (`<path>.json`), each to a partial file renamed
    into place, so an interrupted write leaves the previous weights whole."""
    write_whole(path, lambda partial: torch.save(model.state_dict(), partial))
    return write_sidecar(spec, path)


def write_sidecar(spec: ModelSpec, weights: Path) -> Path:
    """The weights' JSON sidecar (`<weights>.json`), via a partial file renamed into place."""
    return write_text(weights.with_suffix(".json"), json.dumps(spec.to_json(), indent=2) + "\n")


def resolve_weights(model: str | Path) -> Path:
    """`wrist`, `spot`, `photo` or a path to a .pt file with its sidecar, or to an exported
    .onnx file (which holds its sidecar), or `coco:FILE` (kept prefixed, so that what loads it
    knows its kind); missing files are a one-line error."""
    if str(model).startswith(COCO_PREFIX):
        if not Path(str(model).removeprefix(COCO_PREFIX)).is_file():
            raise ConfigError(f"{model}: no such checkpoint file (COCO's: {COCO_WEIGHTS.url})")
        return Path(model)
    path = WEIGHTS_DIR / f"{model}.pt" if str(model) in SHIPPED_MODELS else Path(model)
    onnx = path.suffix == ONNX_SUFFIX
    if not path.is_file():
        make = "spotgrasp export-detector" if onnx else "make weights"
        raise ConfigError(f"{path}: no detector weights here (run `{make}` to make them)")
    if not onnx and not path.with_suffix(".json").is_file():
        raise ConfigError(
            f"{path.with_suffix('.json')}: the weights' JSON sidecar is missing (for "
            f"torchvision's COCO checkpoint, say --model {COCO_PREFIX}{path})"
        )
    return path


def parse_spec(text: str, source: Path) -> ModelSpec:
    """A sidecar's JSON text; `source` names it in the one-line error."""
    try:
        return ModelSpec.from_json(json.loads(text))
    except (ValueError, TypeError, KeyError) as error:
        raise ConfigError(f"{source}: not a detector sidecar: {error}") from None


def load_model(model: str | Path) -> tuple[SSD, ModelSpec]:
    path = resolve_weights(model)
    if str(path).startswith(COCO_PREFIX):
        net, spec = load_coco(Path(str(path).removeprefix(COCO_PREFIX)), score_thresh=EVAL_SCORE)
        return net, ModelSpec(**spec)
    if path.suffix == ONNX_SUFFIX:
        raise ConfigError(f"{path}: an ONNX export; this needs the PyTorch weights (.pt)")
    spec = parse_spec(path.with_suffix(".json").read_text(), path.with_suffix(".json"))
    try:
        net = build_model(spec)
        net.load_state_dict(torch.load(path, map_location="cpu", weights_only=True))
    except (OSError, ValueError, TypeError, KeyError, RuntimeError) as error:
        raise ConfigError(f"{path}: cannot load detector weights: {error}") from None
    return net.eval(), spec


def load_onnx(path: Path) -> tuple[OnnxBackend, ModelSpec]:
    """An exported detector (`export-detector`) in onnxruntime, and the sidecar it holds."""
    try:
        backend = OnnxBackend(path, threads=INFERENCE_THREADS)
    except (RuntimeError, ValueError) as error:
        raise ConfigError(f"{path}: cannot load the ONNX detector: {error}") from None
    if SPEC_KEY not in backend.metadata:
        raise ConfigError(f"{path}: no {SPEC_KEY} in its metadata (not from export-detector)")
    spec = parse_spec(backend.metadata[SPEC_KEY], path)
    if backend.input_size != spec.input_size:
        raise ConfigError(f"{path}: input {backend.input_size}, sidecar {spec.input_size}")
    return backend, spec


def boxes_to_raw(boxes: np.ndarray, rotation: int | None, raw_size: tuple[int, int]) -> np.ndarray:
    """Map xyxy boxes from the upright image back to the raw one (raw_size = width, height)."""
    if rotation is None or len(boxes) == 0:
        return boxes
    width, height = raw_size
    x0, y0, x1, y1 = boxes.T
    if rotation == cv2.ROTATE_90_CLOCKWISE:  # upright (x, y) = (H - y_raw, x_raw)
        return np.stack([y0, height - x1, y1, height - x0], axis=1)
    if rotation == cv2.ROTATE_90_COUNTERCLOCKWISE:  # upright (x, y) = (y_raw, W - x_raw)
        return np.stack([width - y1, x0, width - y0, x1], axis=1)
    raise ValueError(f"unsupported rotation code {rotation}")


class Detector:
    """A trained detector: images or camera frames in, `Detection`s in raw-image pixels out."""

    def __init__(self, backend: Backend, spec: ModelSpec, *, score_threshold: float | None = None):
        """`backend`: the network to run; `score_threshold`: None for the weights' own operating
        point (scores above it are reported)."""
        self.score_threshold = spec.score_threshold if score_threshold is None else score_threshold
        self.backend = backend
        self.spec = spec

    @classmethod
    def load(cls, model: str | Path, *, score_threshold: float | None = None) -> Detector:
        """`wrist`, `spot`, a .pt file or `coco:FILE` (PyTorch), or an exported .onnx file
        (onnxruntime)."""
        # One thread for inference: beside rendering and physics on a small CPU, torch's
        # threads spin against the other work (measured on 2 loaded cores: 33 ms per wrist
        # frame on one thread, 900 ms on two).
        torch.set_num_threads(INFERENCE_THREADS)
        path = resolve_weights(model)
        if path.suffix == ONNX_SUFFIX:
            return cls(*load_onnx(path), score_threshold=score_threshold)
        net, spec = load_model(path)
        backend = TorchBackend(net, spec.input_size, spec.channels)
        return cls(backend, spec, score_threshold=score_threshold)

    @classmethod
    def for_camera(cls, camera: str, **kwargs) -> Detector:
        return cls.load(profile_of(camera), **kwargs)

    def detect(self, frame: CameraFrame, *, search: bool = False) -> list[Detection]:
        """Detect in a camera frame; boxes in the frame's raw image pixels."""
        return self.detect_raw(frame.image, frame.camera, search=search)

    def detect_raw(
        self, image: np.ndarray, camera: str, *, search: bool = False
    ) -> list[Detection]:
        """Detect in a camera's raw image: Spot's rolled images are turned upright first."""
        rotation = PROFILES[profile_of(camera)].upright
        upright = image if rotation is None else cv2.rotate(image, rotation)
        found = self.detect_image(upright, search=search)
        raw_size = (image.shape[1], image.shape[0])
        boxes = boxes_to_raw(
            np.array([d.box_xyxy for d in found]).reshape(-1, 4), rotation, raw_size
        )
        return [Detection(d.label, d.score, b) for d, b in zip(found, boxes, strict=True)]

    def detect_image(self, image: np.ndarray, *, search: bool = False) -> list[Detection]:
        """Detect in an upright image (H x W x 3 RGB or H x W gray, uint8), any size; with
        `search`, also in its tiles (`_search`)."""
        return self._search(image) if search else self._infer(image)

    def _search(self, image: np.ndarray) -> list[Detection]:
        """Look harder, at ten times the cost: the whole image and its overlapping tiles, merged
        by class. A box cut by a tile's edge is dropped: the overlap puts an object under a
        quarter of the image whole in another tile, and a larger one is found in the whole view."""
        height, width = image.shape[:2]
        tile_h, tile_w = height // SEARCH_ZOOM, width // SEARCH_ZOOM
        edges = np.array([0.0, 0.0, tile_w, tile_h])
        found = self._infer(image)
        for y0 in np.linspace(0, height - tile_h, SEARCH_GRID).astype(int):
            for x0 in np.linspace(0, width - tile_w, SEARCH_GRID).astype(int):
                cuts = np.array([x0 > 0, y0 > 0, x0 + tile_w < width, y0 + tile_h < height])
                for d in self._infer(image[y0 : y0 + tile_h, x0 : x0 + tile_w]):
                    if np.any(cuts & (np.abs(d.box_xyxy - edges) < TILE_EDGE_PX)):
                        continue
                    found.append(Detection(d.label, d.score, d.box_xyxy + [x0, y0, x0, y0]))
        return _merge(found, self.spec.classes)

    def _infer(self, image: np.ndarray) -> list[Detection]:
        """One pass of the network on the image resized to its input; boxes in image pixels."""
        scores, boxes = self.backend(
            prepare_input(image, self.spec.input_size, self.backend.channels)
        )
        height, width = image.shape[:2]
        boxes = boxes * np.array([width, height, width, height], np.float32)
        boxes, scores, labels = select_boxes(scores, boxes, self.score_threshold)
        return [
            Detection(self.spec.classes[int(label) - 1], float(score), box)
            for box, score, label in zip(boxes, scores, labels, strict=True)
        ]


def _merge(found: list[Detection], classes: tuple[str, ...]) -> list[Detection]:
    """Class-wise non-maximum suppression over detections from overlapping views."""
    if not found:
        return []
    boxes = torch.tensor(np.array([d.box_xyxy for d in found]), dtype=torch.float32)
    scores = torch.tensor([d.score for d in found])
    labels = torch.tensor([classes.index(d.label) for d in found])
    return [found[i] for i in batched_nms(boxes, scores, labels, NMS_IOU).tolist()]
