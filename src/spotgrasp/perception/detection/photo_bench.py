"""Any PASCAL VOC folder scored as `detect --image` sees it: real photographs included.

Each image goes through the whole `Detector` (resize, model, box mapping), at the image's own
size, as a user's photo does, so a score here is what `spotgrasp detect --image` would find. The
three numbers the real-photo goals are stated in (issue 34): teddy AP@0.5, recall at the model's
operating point, and false bears per image (teddy boxes above the operating point that match no
bear), the last also over the images that hold no bear at all.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np

from spotgrasp.config import ConfigError
from spotgrasp.perception.datasets.data import SPLITS, TARGET_CLASS, read_annotation, read_split
from spotgrasp.perception.detection.detector import EVAL_SCORE, Detector
from spotgrasp.perception.detection.metrics import ClassAccumulator, match


def voc_images(folder: Path, split: str | None) -> list[tuple[Path, Path]]:
    """(image, annotation) pairs of a VOC folder: one split's, or every annotated image."""
    folder = Path(folder)
    unrestored = (folder / "manifest.jsonl").is_file() and not any(
        (folder / "JPEGImages").glob("*")
    )
    if unrestored:  # a committed photo dataset: labels without the photos
        raise ConfigError(
            f"{folder}: its photos are not here; put them back with `spotgrasp dataset restore "
            f"--dataset {folder} --sources DIR` (the folder's README says from where)"
        )
    if not (folder / "Annotations").is_dir() or not (folder / "JPEGImages").is_dir():
        raise ConfigError(f"{folder}: not a VOC folder (needs Annotations/ and JPEGImages/)")
    if split is None:
        ids = sorted(p.stem for p in (folder / "Annotations").glob("*.xml"))
    elif split in SPLITS:
        ids = read_split(folder, split)
    else:
        raise ConfigError(f"split: expected one of {', '.join(SPLITS)}, got '{split}'")
    pairs = []
    for image_id in ids:
        xml = folder / "Annotations" / f"{image_id}.xml"
        images = [p for p in (folder / "JPEGImages").glob(f"{image_id}.*") if p.is_file()]
        if not xml.is_file() or not images:
            raise ConfigError(f"{folder}: {image_id} lacks its image or its annotation")
        pairs.append((images[0], xml))
    if not pairs:
        raise ConfigError(f"{folder}: no annotated images" + (f" in {split}" if split else ""))
    return pairs


def score_voc_folder(
    detector: Detector,
    folder: Path,
    *,
    split: str | None = None,
    operating_score: float | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> dict:
    """Teddy AP@0.5 over the whole score range, and recall and false bears at the operating
    point (`operating_score`, default the model's own); `detector` must report low scores
    (load it with `score_threshold=EVAL_SCORE`)."""
    operating = detector.spec.score_threshold if operating_score is None else operating_score
    pairs = voc_images(folder, split)
    curve, at_point = ClassAccumulator(), ClassAccumulator()
    false_bears = false_on_empty = empty_images = 0
    per_image = []
    for done, (image_path, xml) in enumerate(pairs, 1):
        annotation = read_annotation(xml)
        image = cv2.imread(str(image_path), cv2.IMREAD_COLOR)
        if image is None:
            raise ConfigError(f"{image_path}: not a readable image")
        found = [
            d
            for d in detector.detect_image(cv2.cvtColor(image, cv2.COLOR_BGR2RGB))
            if d.label == TARGET_CLASS
        ]
        bears = [o for o in annotation.objects if o.name == TARGET_CLASS]
        truth = np.array([o.box for o in bears], float).reshape(-1, 4)
        difficult = np.array([o.difficult for o in bears], bool)
        boxes = np.array([d.box_xyxy for d in found], float).reshape(-1, 4)
        scores = np.array([d.score for d in found], float)
        curve.add(match(boxes, scores, truth, difficult))
        kept = scores >= operating
        result = match(boxes[kept], scores[kept], truth, difficult)
        at_point.add(result)
        wrong = int((~result.true_positive & ~result.ignored).sum())
        false_bears += wrong
        if not bears:
            empty_images += 1
            false_on_empty += wrong
        per_image.append(
            {
                "image": image_path.name,
                "bears": int((~difficult).sum()),
                "found": int(result.true_positive.sum()),
                "false_bears": wrong,
                "best_score": round(float(scores.max()), 3) if len(scores) else None,
            }
        )
        if progress is not None:
            progress(done, len(pairs))
    positives = at_point.positives
    found = int(sum(tp.sum() for tp in at_point.true_positive))
    ap = curve.average_precision()
    return {
        "dataset": str(folder),
        "split": split,
        "images": len(pairs),
        "images_without_bear": empty_images,
        "teddy_bear_instances": positives,
        "score_threshold": operating,
        "teddy_ap50": None if np.isnan(ap) else round(ap, 4),
        "teddy_recall": round(found / positives, 4) if positives else None,
        "bears_found": found,
        "false_bears": false_bears,
        "false_bears_per_image": round(false_bears / len(pairs), 4),
        "false_bears_on_images_without_bear": false_on_empty,
        "per_image": per_image,
    }


def score_photos(
    models: list[str],
    folder: Path,
    *,
    split: str | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[dict]:
    """`score_voc_folder` for each model (`Detector.load` names), at each one's own operating
    point."""
    results = []
    for model in models:
        detector = Detector.load(model, score_threshold=EVAL_SCORE)
        result = score_voc_folder(detector, folder, split=split, progress=progress)
        results.append({"model": model, "backend": detector.backend.name, **result})
    return results


def photo_table(results: list[dict]) -> str:
    """The real-photo table: one row per model."""
    lines = [
        "| model | images (without a bear) | bears | teddy AP@0.5 | operating score | "
        "recall | false bears / image (on images without a bear) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in results:
        lines.append(
            f"| {r['model']} | {r['images']} ({r['images_without_bear']}) | "
            f"{r['teddy_bear_instances']} | {_text(r['teddy_ap50'])} | {r['score_threshold']} | "
            f"{_text(r['teddy_recall'])} ({r['bears_found']}/{r['teddy_bear_instances']}) | "
            f"{r['false_bears_per_image']} ({r['false_bears_on_images_without_bear']} on "
            f"{r['images_without_bear']}) |"
        )
    return "\n".join(lines)


def _text(value: float | None) -> str:
    return "-" if value is None else f"{value:.3f}"
