"""Real photographs: the reserved-photo filter, gathering into VOC, and scoring any VOC folder.

The photographs here are made by the tests (smooth random images), never real ones: a reserved
list written for the test stands in for shared/holdout's.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest
from typer.testing import CliRunner

from spotgrasp.cli import app
from spotgrasp.perception.datasets.data import (
    SPLITS,
    TARGET_CLASS,
    VocAnnotation,
    VocObject,
    read_annotation,
    read_split,
    write_annotation,
)
from spotgrasp.perception.datasets.paste import paste_dataset
from spotgrasp.perception.datasets.photo_restore import restore_photos
from spotgrasp.perception.datasets.photos import ReservedPhotos, dhash, gather_photos
from spotgrasp.perception.detection.detector import ModelSpec
from spotgrasp.perception.detection.photo_bench import score_voc_folder
from spotgrasp.perception.types import Detection

REPO = Path(__file__).resolve().parents[1]


def fake_photo(seed: int, size: tuple[int, int] = (640, 480)) -> np.ndarray:
    """A smooth random BGR image: blurred noise, so its difference hash is well defined."""
    rng = np.random.default_rng(seed)
    coarse = rng.integers(0, 256, (12, 16, 3), dtype=np.uint8)
    return cv2.resize(coarse, size, interpolation=cv2.INTER_CUBIC)


def write_reserved(path: Path, photos: list[Path]) -> Path:
    images = [
        {
            "sha256": hashlib.sha256(p.read_bytes()).hexdigest(),
            "dhash": f"{dhash(cv2.imread(str(p))):016x}",
        }
        for p in photos
    ]
    path.write_text(json.dumps({"what": "test list", "images": images}))
    return path


def test_dhash_follows_the_reserved_lists_definition() -> None:
    # 9 x 8 already: no resampling. Row r is brighter on its left at column r only.
    gray = np.full((8, 9), 100, np.uint8)
    for row in range(8):
        gray[row, row] = 200
    expected = int("".join("1" if col == row else "0" for row in range(8) for col in range(8)), 2)
    assert dhash(gray) == expected == 0x8040201008040201


def test_a_resized_copy_of_a_reserved_photo_is_recognised(tmp_path: Path) -> None:
    original = tmp_path / "listed.jpg"
    cv2.imwrite(str(original), fake_photo(1))
    reserved = ReservedPhotos.load(write_reserved(tmp_path / "reserved.json", [original]))
    copy = cv2.resize(cv2.imread(str(original)), (320, 240), interpolation=cv2.INTER_AREA)
    recoded = cv2.imdecode(cv2.imencode(".jpg", copy, [cv2.IMWRITE_JPEG_QUALITY, 60])[1], 1)
    assert reserved.is_reserved(recoded)
    assert reserved.is_reserved(cv2.imread(str(original)), original.read_bytes())
    assert not reserved.is_reserved(fake_photo(2))


def make_labelled_folder(root: Path, bears: dict[str, tuple[float, ...] | None]) -> Path:
    """A VOC folder of fake photos, each with one teddy box or none, and a manifest."""
    (root / "JPEGImages").mkdir(parents=True)
    (root / "Annotations").mkdir()
    manifest = []
    for seed, (name, box) in enumerate(bears.items(), start=10):
        image = fake_photo(seed, (1600, 1200))
        cv2.imwrite(str(root / "JPEGImages" / f"{name}.jpg"), image)
        objects = () if box is None else (VocObject(TARGET_CLASS, box),)
        write_annotation(
            root / "Annotations" / f"{name}.xml", VocAnnotation(name, 1600, 1200, 3, objects)
        )
        manifest.append({"id": name, "licence": "CC0-1.0", "group": name.rstrip("0123456789")})
    (root / "manifest.jsonl").write_text("".join(json.dumps(m) + "\n" for m in manifest))
    return root


def test_gathering_drops_reserved_copies_and_duplicates_and_scales_boxes(tmp_path: Path) -> None:
    labelled = make_labelled_folder(
        tmp_path / "labelled",
        {f"bear{i}": (400.0, 300.0, 800.0, 900.0) for i in range(5)} | {"sofa": None},
    )
    empty = tmp_path / "rooms"
    empty.mkdir()
    for i in range(4):
        cv2.imwrite(str(empty / f"room{i}.png"), fake_photo(100 + i))
    # a reserved photo, present as a smaller re-encoded copy, and one photo twice
    listed = tmp_path / "listed.jpg"
    cv2.imwrite(str(listed), fake_photo(7))
    cv2.imwrite(str(empty / "copy_of_listed.jpg"), cv2.resize(fake_photo(7), (300, 225)))
    cv2.imwrite(str(empty / "room0_again.jpg"), fake_photo(100))
    reserved = ReservedPhotos.load(write_reserved(tmp_path / "reserved.json", [listed]))

    out = tmp_path / "real"
    report = gather_photos([labelled], [empty], out, reserved=reserved, seed=3, max_side=800)

    assert report.reserved == [str(empty / "copy_of_listed.jpg")]
    assert report.duplicates == [str(empty / "room0_again.jpg")]
    assert report.kept == {"with_bear": 5, "without": 5}
    manifest = [json.loads(line) for line in (out / "manifest.jsonl").read_text().splitlines()]
    assert len(manifest) == 10 and all(m["sha256"] and m["dhash"] for m in manifest)
    assert {m["licence"] for m in manifest if m["file"].startswith(str(labelled))} == {"CC0-1.0"}
    # the five frames of group "bear" share a split
    assert sum(any(i.startswith("teddy") for i in read_split(out, s)) for s in SPLITS) == 1
    with_box = [read_annotation(p) for p in sorted((out / "Annotations").glob("teddy_*.xml"))]
    assert len(with_box) == 5
    assert (with_box[0].width, with_box[0].height) == (800, 600)
    assert with_box[0].objects[0].box == pytest.approx((200.0, 150.0, 400.0, 450.0), abs=1.0)
    image = cv2.imread(str(out / "JPEGImages" / f"{with_box[0].image_id}.jpg"))
    assert image.shape == (600, 800, 3)
    splits = {s: read_split(out, s) for s in ("train", "val", "test")}
    assert sum(map(len, splits.values())) == 10
    assert any(i.startswith("room") for i in splits["test"])
    with pytest.raises(ValueError, match="exists"):
        gather_photos([labelled], [], out, reserved=reserved)

    # a training copy at a detector's input size keeps the dev set's ids and splits
    copy = tmp_path / "real_512"
    gather_photos([out], [], copy, reserved=reserved, size=(512, 288), keep_splits=True)
    assert {s: read_split(copy, s) for s in ("train", "val", "test")} == splits
    stretched = read_annotation(copy / "Annotations" / f"{with_box[0].image_id}.xml")
    assert (stretched.width, stretched.height) == (512, 288)
    assert stretched.objects[0].box == pytest.approx((128.0, 72.0, 256.0, 216.0), abs=1.0)


def test_dataset_photos_command_refuses_bad_input(tmp_path: Path) -> None:
    runner = CliRunner()
    result = runner.invoke(app, ["dataset", "photos", "--out", str(tmp_path / "x")])
    assert result.exit_code == 2 and "--labelled or --empty" in result.output
    unlabelled = tmp_path / "unlabelled"
    (unlabelled / "JPEGImages").mkdir(parents=True)
    cv2.imwrite(str(unlabelled / "JPEGImages" / "a.jpg"), fake_photo(1))
    result = runner.invoke(
        app,
        ["dataset", "photos", "--labelled", str(unlabelled), "--out", str(tmp_path / "y")],
    )
    assert result.exit_code == 2 and "needs its VOC annotation" in result.output
    assert "Traceback" not in result.output and not (tmp_path / "y").exists()


class ScriptedDetector:
    """Stands in for a `Detector`: the boxes it 'finds' in each image are given in advance."""

    def __init__(self, found: list[list[tuple[float, tuple[float, ...]]]], operating: float):
        self.spec = replace(ModelSpec.for_camera("wrist"), score_threshold=operating)
        self.found = iter(found)

    def detect_image(self, image: np.ndarray) -> list[Detection]:
        return [Detection(TARGET_CLASS, s, np.array(b, float)) for s, b in next(self.found)]


def test_scoring_a_voc_folder_gives_the_ap_its_boxes_imply(tmp_path: Path) -> None:
    bear = (100.0, 100.0, 300.0, 400.0)
    folder = make_labelled_folder(tmp_path / "tiny", {"a": bear, "b": bear, "c": None})
    detector = ScriptedDetector(
        [
            [(0.9, bear), (0.8, (500.0, 500.0, 600.0, 600.0))],  # a: found, one false bear
            [(0.4, (110.0, 100.0, 300.0, 410.0))],  # b: found, below the operating point
            [(0.6, (10.0, 10.0, 90.0, 90.0))],  # c: no bear, one false bear
        ],
        operating=0.5,
    )
    result = score_voc_folder(detector, folder)
    # ranked: 0.9 hit, 0.8 miss, 0.6 miss, 0.4 hit of 2 bears -> precision envelope 1 to
    # recall 0.5, then 0.5 to recall 1: AP = 0.5 * 1 + 0.5 * 0.5
    assert result["teddy_ap50"] == pytest.approx(0.75)
    assert result["teddy_recall"] == 0.5 and result["bears_found"] == 1
    assert result["false_bears"] == 2 and result["false_bears_per_image"] == pytest.approx(
        2 / 3, abs=1e-4
    )
    assert result["false_bears_on_images_without_bear"] == 1
    assert result["images_without_bear"] == 1


def spotgrasp(*args: str) -> subprocess.CompletedProcess:
    """The installed command in a fresh process, as a user runs it."""
    return subprocess.run(
        [sys.executable, "-m", "spotgrasp", *args], capture_output=True, text=True, timeout=300
    )


def test_bench_detection_scores_a_voc_folder_with_a_shipped_model(tmp_path: Path) -> None:
    folder = make_labelled_folder(tmp_path / "tiny", {"a": (100.0, 100.0, 300.0, 400.0), "c": None})
    out = tmp_path / "out"
    result = spotgrasp(
        "bench",
        "detection",
        "--dataset",
        str(folder),
        "--model",
        "wrist",
        "--json",
        "--out",
        str(out),
    )
    assert result.returncode == 0, result.stderr
    (scores,) = json.loads(result.stdout)["photos"]
    assert scores["images"] == 2 and scores["teddy_bear_instances"] == 1
    assert (out / "detection_tiny.md").is_file() and (out / "detection_tiny.json").is_file()
    result = spotgrasp("bench", "detection", "--dataset", str(out))
    assert result.returncode == 2 and "not a VOC folder" in result.stderr
    assert "Traceback" not in result.stderr


def test_pasting_cuts_out_the_splits_bears_only_and_boxes_what_shows(tmp_path: Path) -> None:
    """A red bear in the train split, a blue one in the test split, on grey photos: pasted
    images hold red where their boxes are, and never blue (no white balance makes grey that
    far from neutral)."""
    folder = tmp_path / "real"
    (folder / "JPEGImages").mkdir(parents=True)
    (folder / "Annotations").mkdir()
    for name, colour in (("train_bear", (0, 0, 255)), ("test_bear", (255, 0, 0))):  # BGR
        image = np.full((480, 640, 3), 128, np.uint8)
        cv2.ellipse(image, (320, 240), (80, 120), 0, 0, 360, colour, -1)
        cv2.imwrite(str(folder / "JPEGImages" / f"{name}.jpg"), image)
        box = (VocObject(TARGET_CLASS, (230.0, 110.0, 410.0, 370.0)),)
        write_annotation(
            folder / "Annotations" / f"{name}.xml", VocAnnotation(name, 640, 480, 3, box)
        )
    (folder / "ImageSets" / "Main").mkdir(parents=True)
    for split in SPLITS:
        ids = {"train": "train_bear\n", "test": "test_bear\n"}.get(split, "")
        (folder / "ImageSets" / "Main" / f"{split}.txt").write_text(ids)
    backgrounds = tmp_path / "rooms"
    backgrounds.mkdir()
    for i in range(3):
        grey = np.full((360, 480, 3), 100 + 20 * i, np.uint8)
        cv2.imwrite(str(backgrounds / f"room{i}.jpg"), grey)

    out = tmp_path / "pasted"
    summary = paste_dataset(
        out, folder, backgrounds, 12, size=(256, 144), seed=1, reserved=ReservedPhotos()
    )
    assert summary["cut_outs"] == ["train_bear:teddy_bear"]
    assert sum(summary["splits"].values()) == 12 and summary["splits"]["test"] == 0
    boxes = 0
    for xml in (out / "Annotations").glob("*.xml"):
        annotation = read_annotation(xml)
        image = cv2.imread(str(out / "JPEGImages" / f"{annotation.image_id}.jpg")).astype(int)
        assert (annotation.width, annotation.height) == (256, 144)
        blue = image[..., 0] > image[..., 2] + 100
        assert blue.sum() < 20, "the test split's bear was pasted"
        for obj in annotation.objects:
            x0, y0, x1, y1 = (int(v) for v in obj.box)
            inside = image[y0:y1, x0:x1]
            red = inside[..., 2] > inside[..., 0] + 100
            assert red.mean() > 0.5, (xml.name, obj.box)  # the box holds the red cut-out
            boxes += 1
    assert boxes >= 6
    result = CliRunner().invoke(
        app,
        [
            "dataset",
            "paste",
            "--objects",
            str(folder),
            "--backgrounds",
            str(backgrounds),
            "--split",
            "test",
            "--out",
            str(tmp_path / "x"),
        ],
    )
    assert result.exit_code == 2 and "never for training" in result.output


def test_detect_image_runs_the_photo_model_which_sees_fewer_bears_in_rooms() -> None:
    """`detect --image` without --model is the model for real cameras' photographs
    (DESIGN 3.6), at its own operating point; on the dev set's train rooms it puts fewer false
    bears than the simulator's wrist model (the test split is for the benchmark only)."""
    from spotgrasp.perception.detection.detect import detect_in_image
    from spotgrasp.perception.detection.detector import EVAL_SCORE, PHOTO_MODEL, Detector

    dev = REPO / "datasets" / "real_dev"
    if not (dev / "JPEGImages" / "room_0002.jpg").is_file():
        pytest.skip("real_dev's photos are not committed: `spotgrasp dataset restore` them")
    result = detect_in_image(dev / "JPEGImages" / "room_0002.jpg")
    assert result["model"] == PHOTO_MODEL
    assert result["score_threshold"] == Detector.load(PHOTO_MODEL).spec.score_threshold
    false_bears = {
        model: score_voc_folder(
            Detector.load(model, score_threshold=EVAL_SCORE), dev, split="train"
        )["false_bears_on_images_without_bear"]
        for model in (PHOTO_MODEL, "wrist")
    }
    assert false_bears[PHOTO_MODEL] < false_bears["wrist"], false_bears


def test_restore_puts_back_each_photo_as_its_sources_commit_holds_it(tmp_path: Path) -> None:
    """The committed labels and manifest rebuild a photo dataset from a clone of each photo's
    source: byte for byte, scaled as the dataset holds it, and only the very file listed."""
    clone = tmp_path / "sources" / "photos"
    (clone / "rooms").mkdir(parents=True)
    cv2.imwrite(str(clone / "rooms" / "small.jpg"), fake_photo(1))  # stored as it came
    cv2.imwrite(str(clone / "rooms" / "large.jpg"), fake_photo(2, (1600, 1200)))  # scaled
    git = ["git", "-C", str(clone), "-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run([*git, "init", "-q"], check=True)
    subprocess.run([*git, "add", "."], check=True)
    subprocess.run([*git, "commit", "-q", "-m", "photos"], check=True)
    commit = subprocess.run(
        [*git, "rev-parse", "HEAD"], check=True, capture_output=True, text=True
    ).stdout.strip()
    folder = tmp_path / "rooms"
    folder.mkdir()
    lines = []
    for name in ("small", "large"):
        data = (clone / "rooms" / f"{name}.jpg").read_bytes()
        (folder / f"{name}.jpg").write_bytes(data)
        lines.append(
            {
                "id": name,
                "source_repo": "someone/photos",
                "source_path": f"rooms/{name}.jpg",
                "source_commit": commit,
                "sha256_original": hashlib.sha256(data).hexdigest(),
            }
        )
    (folder / "manifest.jsonl").write_text("".join(json.dumps(line) + "\n" for line in lines))
    reserved = ReservedPhotos.load(write_reserved(tmp_path / "reserved.json", []))
    dataset = tmp_path / "real"
    gather_photos([], [folder], dataset, reserved=reserved, max_side=800)
    stored = {p.name: p.read_bytes() for p in (dataset / "JPEGImages").iterdir()}
    for name in stored:
        (dataset / "JPEGImages" / name).unlink()
    cv2.imwrite(str(clone / "rooms" / "small.jpg"), fake_photo(3))  # the work tree moved on

    report = restore_photos(dataset, tmp_path / "sources", reserved=reserved)

    assert len(report.restored) == 2 and not report.missing
    assert {p.name: p.read_bytes() for p in (dataset / "JPEGImages").iterdir()} == stored
    assert restore_photos(dataset, tmp_path / "sources", reserved=reserved).present

    # without the history, the work tree's changed file is not the one listed: left out
    subprocess.run(["rm", "-rf", str(clone / ".git")], check=True)
    small = next(n for n in stored if cv2.imread(str(dataset / "JPEGImages" / n)).shape[1] == 640)
    (dataset / "JPEGImages" / small).unlink()
    report = restore_photos(dataset, tmp_path / "sources", reserved=reserved)
    assert list(report.missing) == [small.removesuffix(".jpg")]
    assert "not the listed file" in report.missing[small.removesuffix(".jpg")]
    assert not (dataset / "JPEGImages" / small).exists()
