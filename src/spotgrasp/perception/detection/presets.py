"""Augmentation policies by name (torchvision references style), box-aware via transforms v2.

`report`: the report's random +-15 degree rotations and crops. `full` (the default): those plus
scale jitter, flips and photometric jitter (brightness, contrast, colour, blur, noise). `none`:
no augmentation, for evaluation. Training crops keep the pixel scale (anchors are in pixels)
and, more often than not, hold an object, so that a CPU's few images per second teach something.
"""

from __future__ import annotations

from typing import Any, Literal

import torch
from torchvision.transforms import v2
from torchvision.transforms.v2 import functional as F
from torchvision.transforms.v2._utils import get_bounding_boxes, query_size

Preset = Literal["none", "report", "full"]
PRESETS: tuple[str, ...] = ("none", "report", "full")
ROTATION_DEG = 15.0  # the report's random rotations
P_ROTATE = 0.5
SCALE_JITTER = (0.8, 1.25)  # on top of the datasets' own +-20 % object scale
P_OBJECT_CROP = 0.7  # share of training crops centred near an object
MIN_BOX_PX = 2.0  # boxes cut smaller than this by a crop are dropped
# photometric jitter (fractions of the value, hue in turns)
BRIGHTNESS, CONTRAST, SATURATION, HUE = 0.35, 0.35, 0.35, 0.04
P_BLUR, P_NOISE, NOISE_SIGMA = 0.2, 0.3, 0.03


class ObjectCrop(v2.Transform):
    """A fixed-size crop that, with probability `p_object`, contains a random box's centre."""

    def __init__(self, size: tuple[int, int], p_object: float = P_OBJECT_CROP):
        super().__init__()
        self.size = size  # (height, width)
        self.p_object = p_object

    def make_params(self, flat_inputs: list[Any]) -> dict[str, Any]:
        height, width = query_size(flat_inputs)
        crop_h, crop_w = min(self.size[0], height), min(self.size[1], width)
        boxes = get_bounding_boxes(flat_inputs)
        top = int(torch.randint(0, height - crop_h + 1, ()))
        left = int(torch.randint(0, width - crop_w + 1, ()))
        if len(boxes) and float(torch.rand(())) < self.p_object:
            box = boxes[int(torch.randint(0, len(boxes), ()))]
            cx, cy = float(box[0] + box[2]) / 2, float(box[1] + box[3]) / 2
            top = _window_around(cy, crop_h, height)
            left = _window_around(cx, crop_w, width)
        return {"top": top, "left": left, "height": crop_h, "width": crop_w}

    def transform(self, inpt: Any, params: dict[str, Any]) -> Any:
        return self._call_kernel(F.crop, inpt, **params)


def _window_around(centre: float, size: int, limit: int) -> int:
    """A random window start so that `centre` lies inside the window and the window in the image."""
    low = max(0, int(centre) - size + 1)
    high = min(limit - size, int(centre))
    return int(torch.randint(low, max(low, high) + 1, ()))


def _labels(inputs: Any) -> tuple:
    """Every per-box tensor of a target, so that dropped boxes drop their labels too."""
    target = inputs[1]
    return tuple(target[k] for k in ("labels", "difficult", "distance") if k in target)


def train_transforms(
    preset: Preset, *, crop_size: tuple[int, int] | None, grayscale: bool
) -> v2.Compose:
    """The training pipeline of a preset; crop_size (height, width) or None for whole images."""
    steps: list[v2.Transform] = []
    if preset == "full":
        jitter = v2.ColorJitter(
            BRIGHTNESS, CONTRAST, 0.0 if grayscale else SATURATION, 0.0 if grayscale else HUE
        )
        steps += [jitter, v2.RandomHorizontalFlip()]
    if preset in ("report", "full"):
        steps.append(v2.RandomApply([v2.RandomRotation(ROTATION_DEG)], p=P_ROTATE))
    if preset == "full":
        steps.append(v2.RandomAffine(degrees=0.0, scale=SCALE_JITTER))
    if preset in ("report", "full") and crop_size is not None:
        steps.append(ObjectCrop(crop_size))
    steps.append(v2.ToDtype(torch.float32, scale=True))
    if preset == "full":
        steps += [
            v2.RandomApply([v2.GaussianBlur(5, sigma=(0.3, 1.2))], p=P_BLUR),
            v2.RandomApply([v2.GaussianNoise(sigma=NOISE_SIGMA)], p=P_NOISE),
        ]
    steps += [v2.ClampBoundingBoxes(), v2.SanitizeBoundingBoxes(MIN_BOX_PX, labels_getter=_labels)]
    return v2.Compose(steps)


def eval_transforms() -> v2.Compose:
    return v2.Compose([v2.ToDtype(torch.float32, scale=True)])
