"""Real objects on real photographs: cut-outs of labelled photos pasted onto others, beside decoys.

The simulator has one bear mesh; the world has many bears. A few labelled real photos go further
when each bear in them is cut out (GrabCut, seeded by its box) and pasted, scaled, mirrored and
turned, onto crops of photos with no bear in them, with the edges blended as composite.py does
and one camera response over the whole (Dwibedi et al. 2017, arXiv 1708.01642). Only the split
asked for is cut from, so a dev set's test photos never reach training. Everything derives from
the seed.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from spotgrasp.config import ConfigError
from spotgrasp.files import write_text
from spotgrasp.perception.datasets.composite import (
    EDGE_SIGMA,
    P_HARD_EDGE,
    camera_response,
    crop_to,
)
from spotgrasp.perception.datasets.data import (
    PHOTO,
    SPLITS,
    TARGET_CLASS,
    VocAnnotation,
    VocObject,
    read_annotation,
    read_split,
    write_annotation,
    write_splits,
)
from spotgrasp.perception.datasets.photos import ReservedPhotos, load_photos

MIN_CUT_SIDE = 40  # px: smaller, difficult or border-cut boxes are not cut out
GRABCUT_ITERATIONS = 5
OBJECT_HEIGHT = (0.12, 0.9)  # pasted height as a share of the image's
OBJECTS_PER_IMAGE = (0, 3)  # both ends included; 0 gives a photo with no bear (a negative)
P_NO_OBJECT = 0.2
ROTATION_DEG = 15.0
MIN_VISIBLE = 0.3  # share of a paste's pixels left visible for it to be labelled
DECOYS = (0, 3)  # unlabelled blobs of other photos pasted too, both ends included
DECOY_RAGGEDNESS = 0.6  # how far smooth noise frays a decoy's elliptic edge
PASTE_FRACTIONS = (0.9, 0.1, 0.0)  # train, val: test sets are real photos, not pastes
JPEG_QUALITY = (70, 95)


@dataclass(frozen=True)
class CutOut:
    """One object's pixels (RGB) and its mask (float alpha), cropped to its box."""

    pixels: np.ndarray
    alpha: np.ndarray
    source: str


def cut_outs(folder: Path, split: str, classes: tuple[str, ...] = (TARGET_CLASS,)) -> list[CutOut]:
    """The objects of `classes` in one split of a VOC folder, cut from their photos by GrabCut
    inside their boxes; small, difficult and border-cut ones are left."""
    cuts = []
    for image_id in read_split(folder, split):
        annotation = read_annotation(folder / "Annotations" / f"{image_id}.xml")
        image = cv2.imread(str(folder / "JPEGImages" / f"{image_id}.jpg"), cv2.IMREAD_COLOR)
        if image is None:
            raise ConfigError(f"{folder}: {image_id}.jpg is not a readable image")
        for obj in annotation.objects:
            x0, y0, x1, y1 = (int(round(v)) for v in obj.box)
            usable = obj.name in classes and not (obj.difficult or obj.truncated)
            if not usable or min(x1 - x0, y1 - y0) < MIN_CUT_SIDE:
                continue
            mask = np.zeros(image.shape[:2], np.uint8)
            background, foreground = np.zeros((1, 65)), np.zeros((1, 65))
            cv2.grabCut(
                image,
                mask,
                (x0, y0, x1 - x0, y1 - y0),
                background,
                foreground,
                GRABCUT_ITERATIONS,
                cv2.GC_INIT_WITH_RECT,
            )
            alpha = np.isin(mask, (cv2.GC_FGD, cv2.GC_PR_FGD))[y0:y1, x0:x1].astype(np.float32)
            if alpha.mean() < 0.2:  # GrabCut lost the object: keep the box whole
                alpha[:] = 1.0
            pixels = cv2.cvtColor(image[y0:y1, x0:x1], cv2.COLOR_BGR2RGB)
            cuts.append(CutOut(pixels, alpha, f"{image_id}:{obj.name}"))
    if not cuts:
        raise ConfigError(f"{folder}: no object of {', '.join(classes)} to cut out in {split}")
    return cuts


def paste_dataset(
    out: Path,
    objects: Path,
    backgrounds: Path,
    images: int,
    *,
    size: tuple[int, int],
    seed: int = 0,
    split: str = "train",
    reserved: ReservedPhotos | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> dict:
    """`images` VOC images of `size` (width, height): the bears of `objects`' `split` pasted onto
    crops of the photos in `backgrounds` (reserved ones left out)."""
    if out.exists():
        raise ConfigError(f"{out}: exists; paste into a new folder")
    start = time.perf_counter()
    cuts = cut_outs(objects, split)
    photos = [
        cv2.cvtColor(p, cv2.COLOR_BGR2RGB)
        for p in load_photos(backgrounds, reserved or ReservedPhotos.load())
    ]
    staging = out.with_name(out.name + ".partial")
    for sub in ("JPEGImages", "Annotations"):
        (staging / sub).mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    ids, instances = [], 0
    for index in range(images):
        image_id = f"paste_{seed:04d}_{index:05d}"
        image, boxes = _compose(cuts, photos, size, rng)
        quality = int(rng.integers(*JPEG_QUALITY))
        cv2.imwrite(
            str(staging / "JPEGImages" / f"{image_id}.jpg"),
            cv2.cvtColor(image, cv2.COLOR_RGB2BGR),
            [cv2.IMWRITE_JPEG_QUALITY, quality],
        )
        objs = tuple(
            VocObject(TARGET_CLASS, box, truncated=_cut_by_border(box, size)) for box in boxes
        )
        write_annotation(
            staging / "Annotations" / f"{image_id}.xml",
            VocAnnotation(image_id, size[0], size[1], 3, objs, PHOTO),
        )
        ids.append(image_id)
        instances += len(objs)
        if progress is not None:
            progress(index + 1, images)
    order = np.random.default_rng([seed, 1]).permutation(len(ids))
    cuts_at = np.cumsum([int(round(f * len(ids))) for f in PASTE_FRACTIONS[:2]])
    splits = {
        s: sorted(ids[i] for i in part)
        for s, part in zip(SPLITS, np.split(order, cuts_at), strict=True)
    }
    write_splits(staging, splits)
    summary = {
        "dataset": str(out),
        "kind": "pasted",
        "objects": str(objects),
        "objects_split": split,
        "cut_outs": [c.source for c in cuts],
        "backgrounds": {"folder": str(backgrounds), "photos": len(photos)},
        "images": images,
        "seed": seed,
        "input_size": list(size),
        "splits": {k: len(v) for k, v in splits.items()},
        "instances": {TARGET_CLASS: instances},
        "wall_time_s": round(time.perf_counter() - start, 1),
    }
    write_text(staging / "dataset.json", json.dumps(summary, indent=2) + "\n")
    staging.rename(out)
    return summary


def _compose(
    cuts: list[CutOut], photos: list[np.ndarray], size: tuple[int, int], rng: np.random.Generator
) -> tuple[np.ndarray, list[tuple[float, float, float, float]]]:
    """One background crop with up to OBJECTS_PER_IMAGE cut-outs and DECOYS pasted on it, in a
    random order, and the bears' boxes round the pixels left visible by later pastes (one mostly
    hidden, under MIN_VISIBLE, is no label). The decoys are blobs cut from other photos: were
    only bears pasted, a seam would mean a bear."""
    width, height = size
    canvas = crop_to(photos[int(rng.integers(len(photos)))], size, rng).astype(np.float32)
    bears = 0 if rng.random() < P_NO_OBJECT else int(rng.integers(1, OBJECTS_PER_IMAGE[1] + 1))
    pastes = [cuts[int(rng.integers(len(cuts)))] for _ in range(bears)]
    pastes += [_decoy(photos, height, rng) for _ in range(int(rng.integers(DECOYS[1] + 1)))]
    on_top = np.zeros((height, width), np.int32)  # 1 + index of the bear a pixel shows
    pasted_area = {}
    for index in rng.permutation(len(pastes)):
        cut = pastes[index]
        pixels, alpha = _transformed(cut, height * rng.uniform(*OBJECT_HEIGHT), rng)
        rows, cols = alpha.shape
        left = int(rng.integers(-cols // 4, max(width - 3 * cols // 4, -cols // 4 + 1)))
        top = int(rng.integers(-rows // 4, max(height - 3 * rows // 4, -rows // 4 + 1)))
        x0, y0 = max(left, 0), max(top, 0)
        x1, y1 = min(left + cols, width), min(top + rows, height)
        if x1 <= x0 or y1 <= y0:
            continue
        patch = alpha[y0 - top : y1 - top, x0 - left : x1 - left]
        on_top[y0:y1, x0:x1][patch > 0.5] = index + 1 if index < bears else 0
        if index < bears:
            pasted_area[index] = int((patch > 0.5).sum())
        if rng.random() >= P_HARD_EDGE:
            patch = cv2.GaussianBlur(patch, (0, 0), float(rng.uniform(*EDGE_SIGMA)))
        source = pixels[y0 - top : y1 - top, x0 - left : x1 - left].astype(np.float32)
        region = canvas[y0:y1, x0:x1]
        canvas[y0:y1, x0:x1] = patch[..., None] * source + (1 - patch[..., None]) * region
    boxes = []
    for index, area in sorted(pasted_area.items()):
        ys, xs = np.nonzero(on_top == index + 1)
        if area and len(xs) >= MIN_VISIBLE * area:
            box = (xs.min(), ys.min(), xs.max() + 1, ys.max() + 1)
            boxes.append(tuple(float(v) for v in box))
    return camera_response(canvas, rng), boxes


def _decoy(photos: list[np.ndarray], height: int, rng: np.random.Generator) -> CutOut:
    """A blob of a random photo: an ellipse with a ragged edge (thresholded smooth noise)."""
    photo = photos[int(rng.integers(len(photos)))]
    side = int(rng.uniform(0.3, 1.0) * min(photo.shape[:2]))
    aspect = rng.uniform(0.5, 2.0)
    rows, cols = max(8, int(side / aspect**0.5)), max(8, int(side * aspect**0.5))
    rows, cols = min(rows, photo.shape[0]), min(cols, photo.shape[1])
    top = int(rng.integers(photo.shape[0] - rows + 1))
    left = int(rng.integers(photo.shape[1] - cols + 1))
    yy, xx = np.mgrid[0:rows, 0:cols]
    ellipse = ((yy - rows / 2) / (rows / 2)) ** 2 + ((xx - cols / 2) / (cols / 2)) ** 2
    noise = cv2.resize(rng.random((6, 6)).astype(np.float32), (cols, rows))
    alpha = (ellipse + DECOY_RAGGEDNESS * noise < 1.0).astype(np.float32)
    return CutOut(photo[top : top + rows, left : left + cols], alpha, "decoy")


def _transformed(
    cut: CutOut, target_height: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """The cut-out scaled to `target_height` px, maybe mirrored, turned up to ROTATION_DEG."""
    scale = max(target_height / cut.alpha.shape[0], 1e-3)
    size = (max(1, round(cut.alpha.shape[1] * scale)), max(1, round(cut.alpha.shape[0] * scale)))
    shrink = scale < 1.0
    interpolation = cv2.INTER_AREA if shrink else cv2.INTER_LINEAR
    pixels = cv2.resize(cut.pixels, size, interpolation=interpolation)
    alpha = cv2.resize(cut.alpha, size, interpolation=interpolation)
    if rng.random() < 0.5:
        pixels, alpha = pixels[:, ::-1], alpha[:, ::-1]
    angle = rng.uniform(-ROTATION_DEG, ROTATION_DEG)
    turn = cv2.getRotationMatrix2D((size[0] / 2, size[1] / 2), angle, 1.0)
    pixels = cv2.warpAffine(np.ascontiguousarray(pixels), turn, size, flags=cv2.INTER_LINEAR)
    alpha = cv2.warpAffine(np.ascontiguousarray(alpha), turn, size, flags=cv2.INTER_LINEAR)
    return pixels, alpha


def _cut_by_border(box: tuple[float, float, float, float], size: tuple[int, int]) -> bool:
    return box[0] <= 1 or box[1] <= 1 or box[2] >= size[0] - 1 or box[3] >= size[1] - 1
