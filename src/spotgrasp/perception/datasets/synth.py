"""Synthetic, labelled detector datasets rendered by our own simulation (domain randomisation).

Scenes (synth_scene.py) render as independent jobs on an executor, here or on a Ray
cluster; this module writes what they return and splits the dataset. Everything derives from
`seed`, scene by scene, so a dataset is reproducible on any executor, and a test split made with
another seed shares nothing with training.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

from spotgrasp.executors import ExecutorConfig, ResultLog, run_jobs
from spotgrasp.files import write_text
from spotgrasp.perception.datasets.composite import encode_backdrops
from spotgrasp.perception.datasets.data import (
    CLASSES,
    PROFILES,
    SPLITS,
    DatasetCamera,
    read_annotation,
    write_annotation,
    write_splits,
)
from spotgrasp.perception.datasets.photos import ReservedPhotos, load_photos
from spotgrasp.perception.datasets.synth_looks import Looks, make_textures
from spotgrasp.perception.datasets.synth_scene import (
    MIXES,
    VIEWS_PER_SCENE,
    RenderSize,
    Sample,
    SceneSettings,
    render_scene,
)

FRACTIONS = (0.9, 0.1, 0.0)  # train, val, test: held-out test sets come from other seeds
GENERATION_LOG = "scenes.jsonl"  # the scenes finished, under the dataset folder
ONE_WORKER = ExecutorConfig(workers=1)  # one process beside the caller, as generation was


class DatasetError(RuntimeError):
    """Scenes that could not be rendered (after their retry)."""


def generate_dataset(
    out: Path,
    camera: DatasetCamera,
    images: int,
    *,
    seed: int = 0,
    fractions: tuple[float, float, float] = FRACTIONS,
    size: tuple[int, int] | None = None,
    mix: str = "standard",
    render: RenderSize = "sensor",
    looks: Looks = "training",
    backgrounds: Path | None = None,
    reserved: ReservedPhotos | None = None,
    executor: ExecutorConfig = ONE_WORKER,
    progress: Callable[[int, int], None] | None = None,
) -> dict:
    """Render `images` labelled images of `mix` scenes into a VOC folder; returns a JSON-able
    summary.

    Scenes render as independent jobs on `executor`; each finished one is logged to
    `out/GENERATION_LOG`, so a generation cut off part way continues (called again with the
    same settings) from the scenes it wrote. `size` (width, height) overrides the camera
    profile's input size, to reproduce a model trained before its profile changed. `render`:
    each image rendered at the sensor's resolution and shrunk to the input size (what a real
    camera's pipeline does), or at the size the simulated robot renders it
    (`cameras.images: consumer`), to check that the two look alike to a detector. `looks`: the
    floors and lights the detectors train on, or the unseen ones (UNSEEN_FLOORS, UNSEEN_LIGHTS)
    for a held-out split beyond them. `backgrounds`: a folder of photographs that P_PHOTO of
    views are pasted onto (perception/datasets/composite.py), the `reserved` ones left out."""
    profile = PROFILES[camera] if size is None else replace(PROFILES[camera], input_size=size)
    for sub in ("JPEGImages", "Annotations", "SegmentationObject"):
        (out / sub).mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    header = {
        "camera": camera,
        "images": images,
        "seed": seed,
        "size": profile.input_size,
        "mix": mix,
        "render": render,
        "looks": looks,
    }
    backdrops: tuple[bytes, ...] = ()
    if backgrounds is not None:
        photos = load_photos(backgrounds, reserved or ReservedPhotos.load())
        backdrops = encode_backdrops(photos)
        header["backgrounds"] = {"folder": str(backgrounds), "photos": len(backdrops)}
    with ResultLog(out / GENERATION_LOG, header) as scenes_log:
        ids = [image_id for scene in scenes_log.earlier for image_id in scene["ids"]]
        renderers = {scene["renderer"] for scene in scenes_log.earlier}
        done = {scene["scene"] for scene in scenes_log.earlier}
        jobs = [
            (index, min(VIEWS_PER_SCENE, images - index * VIEWS_PER_SCENE))
            for index in range(math.ceil(images / VIEWS_PER_SCENE))
            if index not in done
        ]
        settings = SceneSettings(
            profile, MIXES[mix], seed, make_textures(seed), render, looks, backdrops
        )
        failed = []
        if progress is not None:
            progress(len(ids), images)
        for result in run_jobs(render_scene, jobs, shared=settings, config=executor):
            if result.error is not None:
                failed.append(f"scene {result.job[0]}: {result.error}")
                continue
            renderer, samples = result.value
            for sample in samples:
                _write_sample(out, sample)
            scene_ids = [sample.annotation.image_id for sample in samples]
            scenes_log.append({"scene": result.job[0], "ids": scene_ids, "renderer": renderer})
            ids += scene_ids
            renderers.add(renderer)
            if progress is not None:
                progress(len(ids), images)
    if failed:
        raise DatasetError(
            f"{len(failed)} scenes failed twice ({'; '.join(failed)}); run again with the same "
            "settings (--resume) to render only them"
        )
    return finish_dataset(
        out,
        camera,
        sorted(ids),  # scene by scene, view by view, in whatever order they finished
        seed=seed,
        fractions=fractions,
        size=profile.input_size,
        mix=mix,
        wall_time=time.perf_counter() - start,
        renderer=",".join(sorted(renderers)),
        render=render,
        looks=looks,
        backgrounds=header.get("backgrounds"),
    )


def finish_dataset(
    out: Path,
    camera: DatasetCamera,
    ids: list[str],
    *,
    seed: int,
    fractions: tuple[float, float, float],
    size: tuple[int, int],
    mix: str,
    wall_time: float,
    renderer: str,
    render: RenderSize = "sensor",
    looks: Looks = "training",
    backgrounds: dict | None = None,
) -> dict:
    """Split the images (a permutation drawn from the seed) and write dataset.json.

    The first n images of a dataset of any size are the same, so a generation cut short can be
    finished with the ids it wrote: it is then the dataset `images=n` would have made.
    """
    order = np.random.default_rng([seed, 1 << 21]).permutation(len(ids))
    cuts = np.cumsum([int(round(f * len(ids))) for f in fractions[:2]])
    splits = {
        split: sorted(ids[i] for i in part)
        for split, part in zip(SPLITS, np.split(order, cuts), strict=True)
    }
    write_splits(out, splits)
    counts = dict.fromkeys(CLASSES, 0)
    for image_id in ids:
        for obj in read_annotation(out / "Annotations" / f"{image_id}.xml").objects:
            counts[obj.name] += 1
    summary = {
        "dataset": str(out),
        "camera": camera,
        "sim_cameras": list(PROFILES[camera].cameras),
        "images": len(ids),
        "seed": seed,
        "input_size": list(size),
        "mix": mix,
        "splits": {k: len(v) for k, v in splits.items()},
        "instances": counts,
        "renderer": renderer,
        "render": render,
        "looks": looks,
        **({} if backgrounds is None else {"backgrounds": backgrounds}),
        "wall_time_s": round(wall_time, 1),
    }
    write_text(out / "dataset.json", json.dumps(summary, indent=2) + "\n")  # marks it complete
    return summary


def _write_sample(out: Path, sample: Sample) -> None:
    """The sample's image, mask and (last: it marks the sample whole) annotation."""
    image_id = sample.annotation.image_id
    (out / "JPEGImages" / f"{image_id}.jpg").write_bytes(sample.jpeg)
    (out / "SegmentationObject" / f"{image_id}.png").write_bytes(sample.mask_png)
    write_annotation(out / "Annotations" / f"{image_id}.xml", sample.annotation)
