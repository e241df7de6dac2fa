"""Real photographs into the project: the reserved-photo filter and a gatherer into VOC folders.

Outside checks hold back photographs listed by hash in shared/holdout/reserved_photos.json
(DESIGN 3.6): every tool here that takes photos in (a real-photo dataset, the backgrounds of a
synthetic one) passes them through `ReservedPhotos`, which knows a copy of a listed photo by its
difference hash even after it was resized or re-encoded.

`gather_photos` turns folders of photos (a VOC folder with boxes, or plain images of rooms without
any object) into one VOC dataset: each photo scaled so its longer side is at most `max_side`,
duplicates and reserved photos dropped, train/val/test splits drawn from a seed within each kind
(with a bear, without), and a manifest line per photo with its source and licence.
"""

from __future__ import annotations

import hashlib
import json
import logging
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import cv2
import numpy as np

from spotgrasp.config import ConfigError
from spotgrasp.files import write_text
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

log = logging.getLogger(__name__)

REPO_ROOT = Path(str(resources.files("spotgrasp"))).parents[1]  # src/spotgrasp -> the checkout
# Where the project's checkout finds the list: shared/ beside the repository (CI lays it there)
DEFAULT_RESERVED = REPO_ROOT.parent / "shared" / "holdout" / "reserved_photos.json"
RESERVED_BITS = 10  # a dhash this close to a listed one is that photograph (the list's own rule)
DUPLICATE_BITS = 6  # two gathered photos this close are one photo twice
IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp", ".webp", ".ppm")
MAX_SIDE = 800  # px: the longer side of a gathered photo (the detectors' inputs are <= 640)
JPEG_QUALITY = 90  # of a photo that had to be resized; one that fits is stored as it came
JPEG_MAGIC = b"\xff\xd8\xff"
# train, val, test: the test split is scored, never tuned on (DESIGN 6: a sealed test)
PHOTO_FRACTIONS = (0.45, 0.15, 0.40)
MANIFEST = "manifest.jsonl"


def dhash(image: np.ndarray) -> int:
    """64-bit difference hash: gray, 9 x 8 by area, bit = left pixel brighter than its right
    neighbour, row-major, first bit most significant (the reserved list's definition)."""
    gray = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY) if image.ndim == 3 else image
    small = cv2.resize(gray, (9, 8), interpolation=cv2.INTER_AREA)
    bits = (small[:, :-1] > small[:, 1:]).flatten()
    return int("".join("1" if b else "0" for b in bits), 2)


def hamming(a: int, b: int) -> int:
    return (a ^ b).bit_count()


def read_photo(path: Path) -> tuple[np.ndarray, bytes]:
    """An image file as BGR uint8, and its bytes (which its sha256 is of); an unreadable one is
    a one-line error."""
    data = Path(path).read_bytes()
    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if image is None:
        raise ConfigError(f"{path}: not a readable image")
    return image, data


@dataclass(frozen=True)
class ReservedPhotos:
    """The photographs no dataset, training, calibration or test may use."""

    sha256: frozenset[str] = frozenset()
    dhashes: tuple[int, ...] = ()
    source: Path | None = None

    @classmethod
    def load(cls, path: Path | None = None) -> ReservedPhotos:
        """The list at `path` (default: shared/holdout's, where this checkout has one). With no
        list to read, nothing is reserved, and a warning says so."""
        path = DEFAULT_RESERVED if path is None else Path(path)
        if not path.is_file():
            log.warning("%s: no reserved-photo list here; no photo is filtered", path)
            return cls()
        try:
            images = json.loads(path.read_text())["images"]
            return cls(
                frozenset(i["sha256"] for i in images),
                tuple(int(i["dhash"], 16) for i in images),
                path,
            )
        except (ValueError, KeyError, TypeError) as error:
            raise ConfigError(f"{path}: not a reserved-photo list: {error}") from None

    def is_reserved(self, image: np.ndarray, data: bytes | None = None) -> bool:
        """Whether the image (its file's bytes too, where known) is a listed photograph."""
        if data is not None and hashlib.sha256(data).hexdigest() in self.sha256:
            return True
        code = dhash(image)
        return any(hamming(code, listed) <= RESERVED_BITS for listed in self.dhashes)


def image_files(folder: Path) -> list[Path]:
    """The image files under a folder, sorted (a VOC folder's JPEGImages/ when it has one)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ConfigError(f"{folder}: no such folder of photos")
    root = folder / "JPEGImages" if (folder / "JPEGImages").is_dir() else folder
    return sorted(p for p in root.rglob("*") if p.suffix.lower() in IMAGE_SUFFIXES)


def load_photos(
    folder: Path, reserved: ReservedPhotos, *, max_side: int = MAX_SIDE
) -> list[np.ndarray]:
    """Every usable photo of a folder (BGR, longer side at most `max_side`), reserved ones
    dropped: backgrounds for synthetic images."""
    photos, dropped = [], 0
    for path in image_files(folder):
        image, data = read_photo(path)
        if reserved.is_reserved(image, data):
            dropped += 1
            continue
        photos.append(_fit(image, max_side))
    if dropped:
        log.info("%s: %d reserved photos left out", folder, dropped)
    if not photos:
        raise ConfigError(f"{folder}: no usable photos in it")
    return photos


def _fit(image: np.ndarray, max_side: int) -> np.ndarray:
    """The image scaled down so its longer side is at most `max_side`."""
    scale = min(1.0, max_side / max(image.shape[:2]))
    if scale == 1.0:
        return image
    size = (round(image.shape[1] * scale), round(image.shape[0] * scale))
    return cv2.resize(image, size, interpolation=cv2.INTER_AREA)


@dataclass
class GatherReport:
    """What a gathering kept and left out, and why."""

    kept: dict[str, int] = field(default_factory=lambda: {"with_bear": 0, "without": 0})
    reserved: list[str] = field(default_factory=list)
    duplicates: list[str] = field(default_factory=list)
    splits: dict[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class _Candidate:
    path: Path
    folder: Path
    labelled: bool
    split: str | None  # the source's own split, kept with `keep_splits`


def gather_photos(
    labelled: Iterable[Path],
    empty: Iterable[Path],
    out: Path,
    *,
    reserved: ReservedPhotos,
    seed: int = 0,
    max_side: int = MAX_SIDE,
    size: tuple[int, int] | None = None,
    keep_splits: bool = False,
    fractions: tuple[float, float, float] = PHOTO_FRACTIONS,
    progress: Callable[[int, int], None] | None = None,
) -> GatherReport:
    """Photos into the VOC dataset `out` (which must not exist yet): `labelled` are VOC folders
    whose every image has an annotation, `empty` folders of photos with no object in them. A
    folder's manifest.jsonl (lines with an "id" = image stem) carries each photo's source and
    licence into the dataset's manifest; its "group" keeps photos of one scene (frames of one
    video) in one split.

    `size` (width, height): store each photo stretched to it, as a detector of that input sees
    it (a training copy), instead of scaled to `max_side`. `keep_splits`: labelled folders are
    gathered datasets whose ids and splits are kept (a training copy has its source's splits).
    """
    out = Path(out)
    if out.exists():
        raise ConfigError(f"{out}: exists; gather into a new folder")
    candidates = []
    for folder in labelled:
        splits = _splits_by_id(folder) if keep_splits else {}
        for path in image_files(folder):
            if keep_splits and path.stem not in splits:
                raise ConfigError(f"{folder}: {path.stem} is in no split (--keep-splits)")
            candidates.append(_Candidate(path, folder, True, splits.get(path.stem)))
    candidates += [
        _Candidate(p, folder, False, None) for folder in empty for p in image_files(folder)
    ]
    if not candidates:
        raise ConfigError("no photos to gather: give --labelled or --empty folders with images")
    staging = out.with_name(out.name + ".partial")
    if staging.exists():
        raise ConfigError(f"{staging}: left by an interrupted gathering; remove it first")
    for sub in ("JPEGImages", "Annotations"):
        (staging / sub).mkdir(parents=True)
    report, seen, manifest = GatherReport(), [], []
    kinds: dict[bool, list[tuple[str, str]]] = {True: [], False: []}  # (id, group)
    kept_splits: dict[str, list[str]] = {split: [] for split in SPLITS}
    sources = {c.folder: _read_manifest(c.folder) for c in candidates}
    for done, candidate in enumerate(candidates, 1):
        image, data = read_photo(candidate.path)
        name = str(candidate.path)
        code = dhash(image)
        if reserved.is_reserved(image, data):
            report.reserved.append(name)
        elif any(hamming(code, other) <= DUPLICATE_BITS for other in seen):
            report.duplicates.append(name)
        else:
            seen.append(code)
            annotation = _annotation_of(candidate, image)
            has_bear = any(o.name == TARGET_CLASS for o in annotation.objects)
            image_id = (
                candidate.path.stem
                if keep_splits
                else (f"{'teddy' if has_bear else 'room'}_{len(manifest):04d}")
            )
            small = _resized(image, size, max_side)
            annotation = _scaled(annotation, image_id, image.shape, small.shape)
            stored = staging / "JPEGImages" / f"{image_id}.jpg"
            if small is image and data[:3] == JPEG_MAGIC:  # the photographer's own file
                stored.write_bytes(data)
            else:
                cv2.imwrite(str(stored), small, [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
            write_annotation(staging / "Annotations" / f"{image_id}.xml", annotation)
            source = sources[candidate.folder].get(candidate.path.stem, {})
            if candidate.split is not None:
                kept_splits[candidate.split].append(image_id)
            else:
                kinds[has_bear].append((image_id, source.get("group", image_id)))
            report.kept["with_bear" if has_bear else "without"] += 1
            manifest.append(
                {
                    **source,
                    "id": image_id,
                    "file": name,
                    "sha256": hashlib.sha256(data).hexdigest(),
                    "dhash": f"{code:016x}",
                    "has_teddy": has_bear,
                }
            )
        if progress is not None:
            progress(done, len(candidates))
    drawn = _split(kinds, fractions, seed)
    splits = {split: sorted(kept_splits[split] + drawn[split]) for split in SPLITS}
    write_splits(staging, splits)
    report.splits = {k: len(v) for k, v in splits.items()}
    write_text(staging / MANIFEST, "".join(json.dumps(m) + "\n" for m in manifest))
    info = {
        "kind": "photos",
        "seed": seed,
        "max_side": None if size else max_side,
        "input_size": None if size is None else list(size),
        "kept_splits": keep_splits,
        "fractions": list(fractions),
        "reserved_list": None if reserved.source is None else str(reserved.source),
        "kept": report.kept,
        "left_out": {"reserved": len(report.reserved), "duplicates": len(report.duplicates)},
        "splits": report.splits,
    }
    write_text(staging / "dataset.json", json.dumps(info, indent=2) + "\n")
    staging.rename(out)
    return report


def _splits_by_id(folder: Path) -> dict[str, str]:
    """Which split of a gathered dataset holds each image."""
    return {
        image_id: split
        for split in SPLITS
        if (Path(folder) / "ImageSets" / "Main" / f"{split}.txt").is_file()
        for image_id in read_split(folder, split)
    }


def _resized(image: np.ndarray, size: tuple[int, int] | None, max_side: int) -> np.ndarray:
    if size is None:
        return _fit(image, max_side)
    return cv2.resize(image, size, interpolation=cv2.INTER_AREA)


def _read_manifest(folder: Path) -> dict[str, dict]:
    """A source folder's manifest.jsonl by image stem ("id"), or nothing."""
    path = Path(folder) / MANIFEST
    if not path.is_file():
        return {}
    entries = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    return {e["id"]: {k: v for k, v in e.items() if k != "id"} for e in entries if "id" in e}


def _annotation_of(candidate: _Candidate, image: np.ndarray) -> VocAnnotation:
    """A labelled photo's own VOC annotation, or an empty one for a photo of nothing."""
    height, width = image.shape[:2]
    if not candidate.labelled:
        return VocAnnotation(candidate.path.stem, width, height, 3, (), PHOTO)
    xml = candidate.folder / "Annotations" / f"{candidate.path.stem}.xml"
    if not xml.is_file():
        raise ConfigError(f"{xml}: a labelled photo needs its VOC annotation")
    annotation = read_annotation(xml)
    if (annotation.width, annotation.height) not in ((width, height), (0, 0)):
        raise ConfigError(
            f"{xml}: labelled at {annotation.width}x{annotation.height}, image is {width}x{height}"
        )
    return annotation


def _scaled(
    annotation: VocAnnotation, image_id: str, before: tuple[int, ...], after: tuple[int, ...]
) -> VocAnnotation:
    """The annotation of an image resized from shape `before` to `after`."""
    sx, sy = after[1] / before[1], after[0] / before[0]
    objects = tuple(
        VocObject(
            o.name,
            (o.box[0] * sx, o.box[1] * sy, o.box[2] * sx, o.box[3] * sy),
            o.difficult,
            o.truncated,
        )
        for o in annotation.objects
    )
    return VocAnnotation(image_id, after[1], after[0], 3, objects, PHOTO)


def _split(
    kinds: dict[bool, list[tuple[str, str]]], fractions: tuple[float, float, float], seed: int
) -> dict[str, list[str]]:
    """Seeded train/val/test splits, drawn within each kind so each split holds both, over
    groups: the photos of one group (frames of one video, say) go to one split together."""
    rng = np.random.default_rng(seed)
    splits: dict[str, list[str]] = {split: [] for split in SPLITS}
    for members in kinds.values():
        groups: dict[str, list[str]] = {}
        for image_id, group in members:
            groups.setdefault(group, []).append(image_id)
        order = [list(groups)[i] for i in rng.permutation(len(groups))]
        bounds = np.round(np.cumsum(fractions) * len(order)).astype(int)
        for split, start, stop in zip(SPLITS, [0, *bounds[:-1]], bounds, strict=True):
            splits[split] += sorted(i for group in order[start:stop] for i in groups[group])
    return splits
