"""Detection datasets in PASCAL VOC layout: what the two detectors see, and reading/writing it.

A dataset folder holds JPEGImages/<id>.jpg, Annotations/<id>.xml, SegmentationObject/<id>.png
(instance masks, pixel value = 1 + the object's index in its annotation, 0 = none) and
ImageSets/Main/{train,val,test}.txt. Images are stored as the detector sees them: resized to the
model's input size and, for Spot's front cameras, turned upright. Each object also records its
distance from the camera (`<distance>`, m), for recall-vs-distance benchmarks.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import cv2

from spotgrasp.config import OBJECT_CLASSES, ConfigError
from spotgrasp.sim.cameras import CameraName

DatasetCamera = Literal["wrist", "spot"]
SPLITS = ("train", "val", "test")
CLASSES: tuple[str, ...] = OBJECT_CLASSES  # teddy_bear first; label 0 is the background
TARGET_CLASS = "teddy_bear"
PHOTO = "photo"  # the camera name of a real photograph's annotation


@dataclass(frozen=True)
class CameraProfile:
    """How one detector sees: which sim cameras feed it, its input size and channels."""

    cameras: tuple[CameraName, ...]
    input_size: tuple[int, int]  # (width, height) of the upright, resized image
    grayscale: bool
    upright: int | None  # cv2.rotate code that turns the raw image upright; None = already
    distance: tuple[float, float]  # m from the camera: range of object placements in datasets


PROFILES: dict[DatasetCamera, CameraProfile] = {
    # 1280x720 scaled by 0.4: a 0.24 m bear at 5 m is ~25 px wide (FACTS §1: f 1298 px)
    "wrist": CameraProfile(("wrist",), (512, 288), False, None, (0.4, 6.0)),
    # 640x480 rolled 90 deg (world up points to raw -x, so clockwise turns it upright, as the
    # report does), at full size: a bear at 3 m is ~33 px wide (f 416 px at the centre); scaled
    # by 0.6 (the first shipped model) the same weights lost recall from 1.5 m on
    "spot": CameraProfile(
        ("spot_left", "spot_right"), (480, 640), True, cv2.ROTATE_90_CLOCKWISE, (0.4, 5.0)
    ),
}


def profile_of(camera: CameraName) -> DatasetCamera:
    """Which detector serves a sim camera."""
    return "wrist" if camera == "wrist" else "spot"


@dataclass(frozen=True)
class VocObject:
    """One labelled instance; box in pixels (x0, y0, x1, y1), x1/y1 exclusive."""

    name: str
    box: tuple[float, float, float, float]
    difficult: bool = False
    truncated: bool = False
    distance: float | None = None  # m from the camera to the object's centre


@dataclass(frozen=True)
class VocAnnotation:
    image_id: str
    width: int
    height: int
    depth: int  # channels
    objects: tuple[VocObject, ...] = field(default_factory=tuple)
    camera: str = ""


def write_annotation(path: Path, ann: VocAnnotation) -> None:
    """VOC XML; boxes as VOC's 1-based inclusive integer pixel coordinates."""
    root = ET.Element("annotation")
    ET.SubElement(root, "folder").text = "JPEGImages"
    ET.SubElement(root, "filename").text = f"{ann.image_id}.jpg"
    made = "real photograph" if ann.camera == PHOTO else "spotgrasp synthetic"
    ET.SubElement(root, "source").text = f"{made}, camera {ann.camera}"
    size = ET.SubElement(root, "size")
    for key, value in (("width", ann.width), ("height", ann.height), ("depth", ann.depth)):
        ET.SubElement(size, key).text = str(value)
    ET.SubElement(root, "segmented").text = "1"
    for obj in ann.objects:
        node = ET.SubElement(root, "object")
        ET.SubElement(node, "name").text = obj.name
        ET.SubElement(node, "pose").text = "Unspecified"
        ET.SubElement(node, "truncated").text = str(int(obj.truncated))
        ET.SubElement(node, "difficult").text = str(int(obj.difficult))
        box = ET.SubElement(node, "bndbox")
        x0, y0, x1, y1 = obj.box
        for key, value in (("xmin", x0 + 1), ("ymin", y0 + 1), ("xmax", x1), ("ymax", y1)):
            ET.SubElement(box, key).text = str(int(round(value)))
        if obj.distance is not None:
            ET.SubElement(node, "distance").text = f"{obj.distance:.3f}"
    ET.indent(root)
    path.write_text(ET.tostring(root, encoding="unicode") + "\n", encoding="utf-8")


def read_annotation(path: Path) -> VocAnnotation:
    """Parse a VOC XML file (ours or any PASCAL VOC one)."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as error:
        raise ConfigError(f"{path}: not a readable VOC annotation: {error}") from None
    size = root.find("size")

    def num(node: ET.Element | None, key: str, default: float = 0.0) -> float:
        child = node.find(key) if node is not None else None
        return float(child.text) if child is not None and child.text else default

    objects = []
    for node in root.iter("object"):
        box = node.find("bndbox")
        distance = node.find("distance")
        objects.append(
            VocObject(
                name=(node.findtext("name") or "").strip(),
                box=(
                    num(box, "xmin") - 1,
                    num(box, "ymin") - 1,
                    num(box, "xmax"),
                    num(box, "ymax"),
                ),
                difficult=bool(int(num(node, "difficult"))),
                truncated=bool(int(num(node, "truncated"))),
                distance=float(distance.text) if distance is not None and distance.text else None,
            )
        )
    return VocAnnotation(
        image_id=path.stem,
        width=int(num(size, "width")),
        height=int(num(size, "height")),
        depth=int(num(size, "depth", 3)),
        objects=tuple(objects),
        camera=(root.findtext("source") or "").rpartition(" ")[2],
    )


def read_split(root: Path, split: str) -> list[str]:
    """Image ids of one split; a missing dataset is a one-line error."""
    path = root / "ImageSets" / "Main" / f"{split}.txt"
    if not path.is_file():
        raise ConfigError(f"{root}: not a VOC dataset (no ImageSets/Main/{split}.txt)")
    return [line.strip() for line in path.read_text().splitlines() if line.strip()]


def write_splits(root: Path, splits: dict[str, list[str]]) -> None:
    folder = root / "ImageSets" / "Main"
    folder.mkdir(parents=True, exist_ok=True)
    for split in SPLITS:
        (folder / f"{split}.txt").write_text("".join(f"{i}\n" for i in splits.get(split, [])))


def dataset_info(root: Path) -> dict | None:
    """What a dataset's dataset.json says of how it was made (None: not written by us)."""
    path = Path(root) / "dataset.json"
    return json.loads(path.read_text()) if path.is_file() else None
