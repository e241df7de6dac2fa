"""A photo dataset rebuilt from its sources. The project commits a real-photo dataset's labels,
splits and manifest, not its photographs: they are other people's. Each manifest line names the
public repository, commit and path a photo came from, and the sha256 of that file.
`restore_photos` downloads nothing: it reads each photo from a local clone of its source
(a work tree, a bare clone or a mirror), checks that it is the very file, and stores it as the
dataset holds it (as it came, or scaled to its annotation's size).
"""

from __future__ import annotations

import hashlib
import json
import subprocess
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from spotgrasp.config import ConfigError
from spotgrasp.files import write_whole
from spotgrasp.perception.datasets.data import read_annotation
from spotgrasp.perception.datasets.photos import JPEG_QUALITY, MANIFEST, ReservedPhotos


@dataclass
class RestoreReport:
    """Which photos were stored, were already there, or could not be (and why)."""

    restored: list[str] = field(default_factory=list)
    present: list[str] = field(default_factory=list)
    missing: dict[str, str] = field(default_factory=dict)  # id -> why


def clone_folders(sources: Path, repo: str) -> list[Path]:
    """Where a clone of `repo` ("owner/name") may sit in `sources`: `name`, `owner+name` (this
    project's mirrors) or `owner/name`."""
    owner, name = repo.split("/", 1)
    return [
        p
        for p in (sources / name, sources / f"{owner}+{name}", sources / owner / name)
        if p.is_dir()
    ]


def source_bytes(clone: Path, commit: str, path: str) -> bytes | None:
    """The file at `path` as of `commit` (git), else as the work tree holds it."""
    shown = subprocess.run(
        ["git", "-C", str(clone), "show", f"{commit}:{path}"], capture_output=True, check=False
    )
    if shown.returncode == 0:
        return shown.stdout
    file = clone / path
    return file.read_bytes() if file.is_file() else None


def restore_photos(
    dataset: Path,
    sources: Path,
    *,
    reserved: ReservedPhotos,
    progress: Callable[[int, int], None] | None = None,
) -> RestoreReport:
    """Fill `dataset`'s JPEGImages/ from clones in `sources`; photos already there and intact
    are kept. A photo whose source file differs from the manifest's sha256 is not stored."""
    dataset, sources = Path(dataset), Path(sources)
    manifest = dataset / MANIFEST
    if not manifest.is_file():
        raise ConfigError(f"{dataset}: no {MANIFEST}: not a gathered photo dataset")
    if not sources.is_dir():
        raise ConfigError(f"{sources}: not a folder of source clones")
    lines = [json.loads(line) for line in manifest.read_text().splitlines() if line.strip()]
    report = RestoreReport()
    for done, line in enumerate(lines, 1):
        _restore_one(dataset, sources, line, reserved, report)
        if progress is not None:
            progress(done, len(lines))
    return report


def _restore_one(
    dataset: Path, sources: Path, line: dict, reserved: ReservedPhotos, report: RestoreReport
) -> None:
    image_id = line["id"]
    target = dataset / "JPEGImages" / f"{image_id}.jpg"
    annotation = read_annotation(dataset / "Annotations" / f"{image_id}.xml")
    size = (annotation.width, annotation.height)  # as the dataset stores the photo
    if target.is_file() and _stored_size(target.read_bytes()) == size:
        report.present.append(image_id)
        return
    want = line.get("sha256_original", line["sha256"])
    clones = clone_folders(sources, line["source_repo"])
    if not clones:
        report.missing[image_id] = f"no clone of {line['source_repo']} in {sources}"
        return
    found = [source_bytes(c, line["source_commit"], line["source_path"]) for c in clones]
    data = next((d for d in found if d is not None and _sha256(d) == want), None)
    if data is None:
        report.missing[image_id] = (
            f"{line['source_repo']}:{line['source_path']} at {line['source_commit'][:12]} "
            "is absent or not the listed file (sha256)"
        )
        return
    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if reserved.is_reserved(image, data):
        report.missing[image_id] = "on the reserved-photo list: never stored"
        return
    if (image.shape[1], image.shape[0]) == size:
        write_whole(target, lambda partial: partial.write_bytes(data))
    else:  # the dataset holds it scaled (gather_photos' --max-side)
        small = cv2.resize(image, size, interpolation=cv2.INTER_AREA)
        write_whole(
            target,
            lambda partial: cv2.imwrite(
                str(partial), small, [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY]
            ),
        )
    report.restored.append(image_id)


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _stored_size(data: bytes) -> tuple[int, int] | None:
    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    return None if image is None else (image.shape[1], image.shape[0])
