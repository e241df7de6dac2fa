"""VOC splits as torchvision detection samples: the one part of the dataset code that needs
torch (rendering and labelling a dataset, perception/datasets/synth.py, does not load it)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np
import torch
from torchvision import tv_tensors

from spotgrasp.config import ConfigError
from spotgrasp.perception.datasets.data import CLASSES, read_annotation, read_split


class VocDetection(torch.utils.data.Dataset):
    """A VOC split as torchvision detection samples: (image tensor, target dict); of one dataset
    or of several, one after the other (a standard one and one of hard negatives, say).

    Targets carry `boxes` (tv_tensors.BoundingBoxes, XYXY), `labels` (1-based indices into
    `classes`), `difficult` and `distance` (NaN when unknown). Unknown class names are skipped.
    """

    def __init__(
        self,
        roots: Path | Sequence[Path],
        split: str,
        *,
        classes: tuple[str, ...] = CLASSES,
        grayscale: bool = False,
        transforms=None,
    ):
        roots = (Path(roots),) if isinstance(roots, str | Path) else tuple(map(Path, roots))
        self.classes = classes
        self.grayscale = grayscale
        self.transforms = transforms
        self.samples = [
            (root, read_annotation(root / "Annotations" / f"{i}.xml"))
            for root in roots
            for i in read_split(root, split)
        ]

    def __len__(self) -> int:
        return len(self.samples)

    @property
    def image_size(self) -> tuple[int, int] | None:
        """(width, height) shared by every image of the split; None if they differ."""
        sizes = {(a.width, a.height) for _, a in self.samples}
        return sizes.pop() if len(sizes) == 1 else None

    def __getitem__(self, index: int):
        root, ann = self.samples[index]
        path = root / "JPEGImages" / f"{ann.image_id}.jpg"
        array = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE if self.grayscale else cv2.IMREAD_COLOR)
        if array is None:
            raise ConfigError(f"{path}: not a readable image")
        if self.grayscale:
            tensor = torch.from_numpy(array)[None]
        else:
            tensor = torch.from_numpy(cv2.cvtColor(array, cv2.COLOR_BGR2RGB)).permute(2, 0, 1)
        image = tv_tensors.Image(tensor)
        objects = [o for o in ann.objects if o.name in self.classes]
        boxes = torch.tensor([o.box for o in objects], dtype=torch.float32).reshape(-1, 4)
        target = {
            "boxes": tv_tensors.BoundingBoxes(
                boxes, format="XYXY", canvas_size=tuple(image.shape[-2:])
            ),
            "labels": torch.tensor(
                [self.classes.index(o.name) + 1 for o in objects], dtype=torch.int64
            ),
            "difficult": torch.tensor([o.difficult for o in objects], dtype=torch.bool),
            "distance": torch.tensor(
                [np.nan if o.distance is None else o.distance for o in objects], dtype=torch.float32
            ),
        }
        if self.transforms is not None:
            image, target = self.transforms(image, target)
        return image, target


def collate(batch: list) -> tuple[list, list]:
    """Detection batches are lists: images may differ in size, targets in length."""
    return tuple(zip(*batch, strict=True))  # type: ignore[return-value]
