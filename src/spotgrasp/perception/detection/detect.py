"""`detect`: run a detector on one camera of a scene (with the true boxes beside, for scoring) or
on any image file, so that users can try their own photos. Results per DESIGN.md §3.3."""

from __future__ import annotations

import time
from pathlib import Path

import cv2
import numpy as np

from spotgrasp.config import ConfigError, SceneConfig
from spotgrasp.geometry import Intrinsics, Pose
from spotgrasp.perception.datasets.data import profile_of
from spotgrasp.perception.detection.detector import PHOTO_MODEL, Detector
from spotgrasp.perception.detection.metrics import iou_matrix
from spotgrasp.perception.types import SEARCH_ZOOM, Detection
from spotgrasp.record import Recorder
from spotgrasp.sim.cameras import CameraName
from spotgrasp.sim.world import World

TRUTH_COLOUR, DETECTION_COLOUR = (80, 200, 80), (255, 60, 40)  # RGB: green truth, red detections
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp")


def detect_in_scene(
    scene: SceneConfig,
    camera: CameraName,
    *,
    model: str | Path | None = None,
    out: Path | None = None,
    recorder: Recorder | None = None,
    score_threshold: float | None = None,
    search: bool = False,
) -> dict:
    """Render `camera` in the settled scene and detect; truth boxes come from the segmentation.
    `search`: the whole image and its tiles, as a first look does (`Detector.detect_image`)."""
    detector = Detector.load(model or profile_of(camera), score_threshold=score_threshold)
    with World(scene) as world:
        frame = world.capture(camera, segmentation=True, zoom=SEARCH_ZOOM if search else 1.0)
        bodies, steps = dict(world.objects), world.sim.steps
    start = time.perf_counter()
    detections = detector.detect(frame, search=search)
    latency = time.perf_counter() - start
    truth = []
    classes = {o.name: o.object_class for o in scene.objects}
    for name, body in bodies.items():
        ys, xs = np.nonzero(frame.image_segmentation == body)
        if len(xs):
            box = np.array([xs.min(), ys.min(), xs.max() + 1, ys.max() + 1], float)
            truth.append({"name": name, "class": classes[name], "bbox_xyxy": box.tolist()})
    for item in truth:  # the best-overlapping detection of the object's own class, for scoring
        same = [d for d in detections if d.label == item["class"]]
        ious = iou_matrix(np.array([item["bbox_xyxy"]]), np.array([d.box_xyxy for d in same]))
        item["best_iou"] = round(float(ious.max()), 3) if same else 0.0
    if recorder is not None:
        recorder.set_time(step=steps, sim_time=frame.time)
        recorder.log_camera(
            camera, intrinsics=frame.image_intrinsics, pose=frame.image_pose, image=frame.image
        )
        _log_detections(recorder, camera, detections)
    result = {
        "camera": camera,
        "model": str(detector.spec.camera if model is None else model),
        "detections": [d.to_json() for d in detections],
        "backend": detector.backend.name,
        "latency_ms": round(1000 * latency, 2),
        "score_threshold": detector.score_threshold,
        "truth": truth,
    }
    if out is not None:
        _draw(frame.image, detections, [t["bbox_xyxy"] for t in truth], out)
        result["image"] = str(out)
    return result


def detect_in_image(
    path: Path,
    *,
    model: str | Path = PHOTO_MODEL,
    out: Path | None = None,
    recorder: Recorder | None = None,
    score_threshold: float | None = None,
    search: bool = False,
) -> dict:
    """Detect in an upright image file of any size (colour or grayscale)."""
    detector = Detector.load(model, score_threshold=score_threshold)
    image = read_image(path, grayscale=detector.spec.grayscale)
    start = time.perf_counter()
    detections = detector.detect_image(image, search=search)
    latency = time.perf_counter() - start
    if recorder is not None:
        recorder.log_camera(
            "image", intrinsics=_nominal_lens(image), pose=Pose.identity(), image=image
        )
        _log_detections(recorder, "image", detections)
    result = {
        "camera": "image",
        "image_file": str(path),
        "model": str(model),
        "detections": [d.to_json() for d in detections],
        "backend": detector.backend.name,
        "latency_ms": round(1000 * latency, 2),
        "score_threshold": detector.score_threshold,
    }
    if out is not None:
        _draw(image, detections, [], out)
        result["image"] = str(out)
    return result


def read_image(path: Path, *, grayscale: bool) -> np.ndarray:
    """RGB (or gray) uint8; an unreadable file is a one-line `ConfigError`."""
    if not Path(path).is_file():
        raise ConfigError(f"{path}: no such image file")
    image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE if grayscale else cv2.IMREAD_COLOR)
    if image is None:
        raise ConfigError(f"{path}: not a readable image (PNG, JPEG, BMP, ...)")
    return image if grayscale else cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


def _draw(image: np.ndarray, detections: list[Detection], truth: list, out: Path) -> None:
    """Truth boxes in green, detections in red with label and score."""
    if out.suffix.lower() not in IMAGE_SUFFIXES:
        raise ConfigError(f"--out: expected an image file name ({', '.join(IMAGE_SUFFIXES)})")
    canvas = cv2.cvtColor(image, cv2.COLOR_GRAY2RGB) if image.ndim == 2 else image.copy()
    for box in truth:
        x0, y0, x1, y1 = (int(round(v)) for v in box)
        cv2.rectangle(canvas, (x0, y0), (x1, y1), TRUTH_COLOUR, 1)
    for d in detections:
        x0, y0, x1, y1 = (int(round(v)) for v in d.box_xyxy)
        cv2.rectangle(canvas, (x0, y0), (x1, y1), DETECTION_COLOUR, 2)
        cv2.putText(
            canvas,
            f"{d.label} {d.score:.2f}",
            (x0, max(12, y0 - 4)),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.5,
            DETECTION_COLOUR,
            1,
            cv2.LINE_AA,
        )
    out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out), cv2.cvtColor(canvas, cv2.COLOR_RGB2BGR))


def _log_detections(recorder: Recorder, camera: str, detections: list[Detection]) -> None:
    recorder.log_detections(
        camera,
        boxes_xyxy=np.array([d.box_xyxy for d in detections]).reshape(-1, 4),
        labels=[d.label for d in detections],
        scores=[d.score for d in detections],
    )


def _nominal_lens(image: np.ndarray) -> Intrinsics:
    """A pinhole for an image file of unknown optics (for display only)."""
    height, width = image.shape[:2]
    return Intrinsics.centred(width, height, float(max(width, height)))
