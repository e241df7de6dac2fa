"""Where the detector's network runs: PyTorch or onnxruntime, on the same graph.

`SSDGraph` is a trained SSD cut where jetson-inference's detectNet takes over (FACTS §7): the
backbone, head and box decoding, no NMS. `TorchBackend` runs it in PyTorch, `OnnxBackend` runs
the ONNX file `export-detector` writes from it; `prepare_input` feeds either and `select_boxes`
post-processes either's outputs, so that the two report the same detections. The only module
that imports onnxruntime.
"""

from __future__ import annotations

from itertools import pairwise
from pathlib import Path
from typing import Protocol

import cv2
import numpy as np
import onnxruntime
import torch
from torch import Tensor, nn
from torch.nn.utils.fusion import fuse_conv_bn_eval
from torchvision.models.detection.image_list import ImageList
from torchvision.models.detection.ssd import SSD
from torchvision.ops import batched_nms

INPUT_MEAN = INPUT_STD = 0.5  # [0, 1] -> [-1, 1], as SSDLite (and detectNet's input_0)
NMS_IOU = 0.5
TOPK_CANDIDATES = 200  # per class, before NMS (torchvision SSD's default)
DETECTIONS_PER_IMAGE = 100  # after NMS (torchvision SSD's default)
INPUT_NAME = "input_0"  # detectNet's --input-blob
OUTPUT_NAMES = ("scores", "boxes")  # detectNet's --output-cvg and --output-bbox
SPEC_KEY = "spotgrasp_spec"  # the ONNX file's metadata entry that holds the weights' sidecar


class SSDGraph(nn.Module):
    """A normalised 1 x C x H x W image in; per anchor, the class softmax (1 x N x C, background
    first) and the decoded corner box normalised to the input (1 x N x 4) out. The anchors are
    fixed, for the one input size (width, height)."""

    def __init__(self, model: SSD, input_size: tuple[int, int], channels: int):
        super().__init__()
        self.backbone, self.head, self.box_coder = model.backbone, model.head, model.box_coder
        width, height = input_size
        probe = torch.zeros(1, channels, height, width)
        with torch.no_grad():
            features = list(self.backbone.eval()(probe).values())
            anchors = model.anchor_generator(ImageList(probe, [(height, width)]), features)[0]
        self.register_buffer("anchors", anchors)
        self.register_buffer("size", torch.tensor([width, height] * 2, dtype=torch.float32))

    def forward(self, image: Tensor) -> tuple[Tensor, Tensor]:
        out = self.head(list(self.backbone(image).values()))
        boxes = self.box_coder.decode_single(out["bbox_regression"][0], self.anchors)
        return out["cls_logits"].softmax(dim=-1), (boxes / self.size).clamp(0.0, 1.0)[None]


class Backend(Protocol):
    """Runs the graph on one prepared input (`prepare_input`): scores N x C and normalised
    boxes N x 4, as numpy arrays."""

    name: str
    channels: int  # what its input holds: 1 (gray) or 3 (RGB)

    def __call__(self, batch: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


class TorchBackend:
    """The `SSDGraph` of a trained model in PyTorch, its batch norms folded: a frame on one
    thread took 33 ms instead of 47 (wrist) and 50 instead of 82 (Spot) on 2026-12-17."""

    name = "torch"

    def __init__(self, model: SSD, input_size: tuple[int, int], channels: int):
        self.graph = SSDGraph(fold_batch_norms(model), input_size, channels).eval()
        self.channels = channels

    def __call__(self, batch: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        with torch.inference_mode():
            scores, boxes = self.graph(torch.from_numpy(batch))
        return scores[0].numpy(), boxes[0].numpy()


class OnnxBackend:
    """An exported `SSDGraph` in onnxruntime on the CPU; its input size (width, height),
    channels and metadata are the file's."""

    name = "onnx"

    def __init__(self, path: Path, *, threads: int):
        options = onnxruntime.SessionOptions()
        options.intra_op_num_threads = options.inter_op_num_threads = threads
        self.session = onnxruntime.InferenceSession(
            str(path), options, providers=["CPUExecutionProvider"]
        )
        inputs = self.session.get_inputs()
        if [i.name for i in inputs] != [INPUT_NAME] or len(inputs[0].shape) != 4:
            raise ValueError(f"expected one 1 x C x H x W input named {INPUT_NAME}")
        _, channels, height, width = inputs[0].shape
        self.channels, self.input_size = int(channels), (int(width), int(height))
        self.metadata: dict[str, str] = self.session.get_modelmeta().custom_metadata_map

    def __call__(self, batch: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        scores, boxes = self.session.run(OUTPUT_NAMES, {INPUT_NAME: np.ascontiguousarray(batch)})
        return scores[0], boxes[0]


def fold_batch_norms(model: nn.Module) -> nn.Module:
    """Fold each batch norm that follows a convolution into it, in place, for inference: the
    same outputs without a pass over every feature map per norm. The model can no longer train."""
    for block in model.modules():
        if not isinstance(block, nn.Sequential):
            continue
        for i, (conv, norm) in enumerate(pairwise(list(block))):
            if isinstance(conv, nn.Conv2d) and isinstance(norm, nn.BatchNorm2d):
                block[i] = fuse_conv_bn_eval(conv.eval(), norm.eval())
                block[i + 1] = nn.Identity()
    return model.eval()


def prepare_input(image: np.ndarray, input_size: tuple[int, int], channels: int) -> np.ndarray:
    """An upright uint8 image (H x W x 3 RGB or H x W gray) as a backend's input: gray or RGB
    as `channels` says, resized to `input_size` (width, height), normalised; 1 x C x H x W laid
    out channels-last (~1.5x faster in PyTorch on CPU, measured)."""
    if channels == 1 and image.ndim == 3:
        image = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
    elif channels == 3 and image.ndim == 2:
        image = cv2.cvtColor(image, cv2.COLOR_GRAY2RGB)
    small = cv2.resize(image, input_size, interpolation=cv2.INTER_AREA)
    normalised = (small.astype(np.float32) - 255.0 * INPUT_MEAN) / (255.0 * INPUT_STD)
    return normalised[None, None] if normalised.ndim == 2 else normalised.transpose(2, 0, 1)[None]


def select_boxes(
    scores: np.ndarray, boxes: np.ndarray, score_threshold: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """torchvision SSD's post-processing on a backend's outputs: per class (1 onwards), the
    scores above the threshold, the best TOPK_CANDIDATES of them; then class-wise NMS at NMS_IOU
    and the best DETECTIONS_PER_IMAGE. Boxes, scores and labels, best first."""
    all_scores, all_boxes = torch.from_numpy(scores), torch.from_numpy(boxes)
    kept_boxes, kept_scores, kept_labels = [], [], []
    for label in range(1, all_scores.shape[1]):
        keep = all_scores[:, label] > score_threshold
        best, order = all_scores[keep, label].topk(min(TOPK_CANDIDATES, int(keep.sum())))
        kept_boxes.append(all_boxes[keep][order])
        kept_scores.append(best)
        kept_labels.append(torch.full_like(order, label))
    picked_boxes, picked_scores, labels = (
        torch.cat(kept) for kept in (kept_boxes, kept_scores, kept_labels)
    )
    keep = batched_nms(picked_boxes, picked_scores, labels, NMS_IOU)[:DETECTIONS_PER_IMAGE]
    return picked_boxes[keep].numpy(), picked_scores[keep].numpy(), labels[keep].numpy()
