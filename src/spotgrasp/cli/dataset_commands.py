"""`spotgrasp dataset generate | photos | paste | restore`: labelled detector datasets, rendered
by the simulator or gathered from real photographs (reserved photos always left out)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from spotgrasp.cli.common import (
    AddressOption,
    ExecutorOption,
    JsonOption,
    UsageError,
    WorkersOption,
    executor_option,
    image_size,
    progress_bar,
    run_command,
)

app = typer.Typer(
    help="Labelled detector datasets: synthetic renders and real photographs.", no_args_is_help=True
)
FolderList = list[Path] | None
DatasetCameraOption = Annotated[
    str, typer.Option("--camera", help="wrist (colour) or spot (grayscale front cameras).")
]


def dataset_camera(camera: str) -> str:
    """The --camera value of a dataset's camera, checked."""
    if camera not in ("wrist", "spot"):
        raise UsageError(f"--camera: expected wrist or spot, got '{camera}'")
    return camera


@app.command("generate")
def dataset_generate(
    out: Annotated[Path, typer.Option("--out", file_okay=False, help="New dataset folder.")],
    camera: DatasetCameraOption = "wrist",
    images: Annotated[int, typer.Option("--images", min=1, help="Images to render.")] = 1000,
    seed: Annotated[int, typer.Option("--seed", min=0)] = 0,
    test_only: Annotated[
        bool, typer.Option("--test-only", help="Put every image in the test split (held out).")
    ] = False,
    val_only: Annotated[
        bool,
        typer.Option(
            "--val-only",
            help="Put every image in the val split: a set to calibrate trained weights on.",
        ),
    ] = False,
    size: Annotated[
        str | None,
        typer.Option(
            "--size",
            metavar="WxH",
            help="Stored (upright) image size; default: the camera's detector input size.",
        ),
    ] = None,
    mix: Annotated[
        str,
        typer.Option(
            "--mix",
            help="What scenes hold: standard; cluttered (3-8 catalogue objects, nearly all in "
            "view, fewer bears: hard negatives); far (every bear 3.5-6 m away); junk (6-12 "
            "unlabelled procedural shapes, nearly all in view, fewer bears); or edge (bears cut "
            "by the image border, labelled with their visible box).",
        ),
    ] = "standard",
    workers: WorkersOption = 1,
    render_at: Annotated[
        str,
        typer.Option(
            "--render",
            help="sensor: each image rendered at the sensor's resolution, then shrunk to the "
            "input size (as a real camera's is); consumer: rendered at the size the simulated "
            "robot renders it (scene key cameras.images), to compare the two.",
        ),
    ] = "sensor",
    looks: Annotated[
        str,
        typer.Option(
            "--looks",
            help="training: the floors and lights the detectors train on; unseen: floor tints "
            "and light directions outside them (the wide benchmark family's), for a held-out "
            "split beyond the training looks.",
        ),
    ] = "training",
    backgrounds: Annotated[
        Path | None,
        typer.Option(
            "--backgrounds",
            file_okay=False,
            help="A folder of photographs (your own lab's, say): most views are pasted onto "
            "them, objects over the photo instead of the simulated floor. Reserved photos "
            "(see `dataset photos --help`) are left out.",
        ),
    ] = None,
    executor: ExecutorOption = "local",
    address: AddressOption = None,
    resume: Annotated[
        bool,
        typer.Option(
            "--resume", help="Finish a generation cut off part way, from the scenes it wrote."
        ),
    ] = False,
    json_output: JsonOption = False,
) -> None:
    """Render labelled images (PASCAL VOC) with domain randomisation, deterministic from --seed
    (the same images on any executor and number of workers)."""

    def command() -> dict:
        kind = dataset_camera(camera)
        size_wh = None if size is None else image_size(size)
        if test_only and val_only:
            raise UsageError("--test-only and --val-only each take every image: pick one")
        config = executor_option(executor, workers, address)
        if resume and (out / "dataset.json").exists():
            raise UsageError(f"--resume: {out} is a finished dataset; choose a new --out")
        if not resume and out.exists() and any(out.iterdir()):
            raise UsageError(
                f"--out: {out} is not empty; choose a new folder, or --resume a generation "
                "cut off there"
            )
        from spotgrasp.perception.datasets.synth import (
            FRACTIONS,
            MIXES,
            DatasetError,
            generate_dataset,
        )

        if mix not in MIXES:
            raise UsageError(f"--mix: expected one of {', '.join(MIXES)}, got '{mix}'")
        if render_at not in ("sensor", "consumer"):
            raise UsageError(f"--render: expected sensor or consumer, got '{render_at}'")
        if looks not in ("training", "unseen"):
            raise UsageError(f"--looks: expected training or unseen, got '{looks}'")
        fractions = (0.0, 0.0, 1.0) if test_only else (0.0, 1.0, 0.0) if val_only else FRACTIONS
        with progress_bar(f"render {kind}") as advance:
            try:
                return generate_dataset(
                    out,
                    kind,
                    images,
                    seed=seed,
                    fractions=fractions,
                    size=size_wh,
                    mix=mix,
                    render=render_at,
                    looks=looks,
                    backgrounds=backgrounds,
                    executor=config,
                    progress=advance,
                )
            except DatasetError as error:
                typer.echo(f"error: {error}", err=True)
                raise typer.Exit(code=1) from None

    def render(summary: dict) -> str:
        return (
            f"{summary['dataset']}: {summary['images']} images, splits {summary['splits']}, "
            f"instances {summary['instances']} ({summary['wall_time_s']:.0f} s)"
        )

    run_command(command, json_output, render)


@app.command("photos")
def dataset_photos(
    out: Annotated[Path, typer.Option("--out", file_okay=False, help="New dataset folder.")],
    labelled: Annotated[
        FolderList,
        typer.Option(
            "--labelled",
            file_okay=False,
            help="A VOC folder of photos with their boxes (JPEGImages/, Annotations/); repeatable.",
        ),
    ] = None,
    empty: Annotated[
        FolderList,
        typer.Option(
            "--empty",
            file_okay=False,
            help="A folder of photos with no object in them (rooms, floors: hard negatives); "
            "repeatable.",
        ),
    ] = None,
    reserved: Annotated[
        Path | None,
        typer.Option(
            "--reserved",
            dir_okay=False,
            help="The reserved-photo list (default: shared/holdout/reserved_photos.json beside "
            "this checkout). Photos on it, or copies of them, are left out.",
        ),
    ] = None,
    seed: Annotated[int, typer.Option("--seed", min=0, help="Draws the splits.")] = 0,
    max_side: Annotated[
        int, typer.Option("--max-side", min=64, help="Longer side of a stored photo (px).")
    ] = 800,
    size: Annotated[
        str | None,
        typer.Option(
            "--size",
            metavar="WxH",
            help="Store every photo stretched to this size, as a detector with that input sees "
            "it (a training copy; 512x288 for the wrist model) instead of --max-side.",
        ),
    ] = None,
    keep_splits: Annotated[
        bool,
        typer.Option(
            "--keep-splits",
            help="The --labelled folders are gathered datasets: keep their ids and splits (to "
            "make a training copy of a dev set with --size).",
        ),
    ] = False,
    json_output: JsonOption = False,
) -> None:
    """Gather photographs into a PASCAL VOC dataset with train/val/test splits (each holding
    photos with and without a bear) and a manifest of every photo's source and licence (from a
    manifest.jsonl beside the photos). Duplicates and reserved photos are left out."""

    def command() -> dict:
        if not labelled and not empty:
            raise UsageError("give at least one --labelled or --empty folder of photos")
        if out.exists():
            raise UsageError(f"--out: {out} exists; choose a new folder")
        from spotgrasp.perception.datasets.photos import ReservedPhotos, gather_photos

        with progress_bar("gather photos") as advance:
            report = gather_photos(
                labelled or [],
                empty or [],
                out,
                reserved=ReservedPhotos.load(reserved),
                seed=seed,
                max_side=max_side,
                size=None if size is None else image_size(size),
                keep_splits=keep_splits,
                progress=advance,
            )
        return {
            "dataset": str(out),
            "kept": report.kept,
            "left_out_reserved": report.reserved,
            "left_out_duplicates": report.duplicates,
            "splits": report.splits,
        }

    def render(summary: dict) -> str:
        return (
            f"{summary['dataset']}: {summary['kept']['with_bear']} photos with a bear, "
            f"{summary['kept']['without']} without; splits {summary['splits']}; left out "
            f"{len(summary['left_out_reserved'])} reserved, "
            f"{len(summary['left_out_duplicates'])} duplicates"
        )

    run_command(command, json_output, render)


@app.command("paste")
def dataset_paste(
    out: Annotated[Path, typer.Option("--out", file_okay=False, help="New dataset folder.")],
    objects: Annotated[
        Path,
        typer.Option(
            "--objects",
            file_okay=False,
            help="A VOC dataset of real photos (`dataset photos`) whose bears are cut out.",
        ),
    ],
    backgrounds: Annotated[
        Path,
        typer.Option(
            "--backgrounds",
            file_okay=False,
            help="A folder of photos with no bear in them to paste onto (reserved ones are "
            "left out).",
        ),
    ],
    images: Annotated[int, typer.Option("--images", min=1, help="Images to make.")] = 1000,
    size: Annotated[
        str, typer.Option("--size", metavar="WxH", help="Image size: a detector's input.")
    ] = "512x288",
    split: Annotated[
        str, typer.Option("--split", help="The split of --objects to cut from (never test).")
    ] = "train",
    seed: Annotated[int, typer.Option("--seed", min=0)] = 0,
    json_output: JsonOption = False,
) -> None:
    """Real bears on real photos: the bears of one split of a photo dataset cut out (GrabCut in
    their boxes) and pasted, scaled, mirrored and turned, onto other photos (PASCAL VOC, train
    and val splits, deterministic from --seed)."""

    def command() -> dict:
        if split == "test":
            raise UsageError("--split test: a test split is for scoring, never for training")
        if out.exists():
            raise UsageError(f"--out: {out} exists; choose a new folder")
        from spotgrasp.perception.datasets.paste import paste_dataset

        with progress_bar("paste") as advance:
            return paste_dataset(
                out,
                objects,
                backgrounds,
                images,
                size=image_size(size),
                seed=seed,
                split=split,
                progress=advance,
            )

    def render(summary: dict) -> str:
        return (
            f"{summary['dataset']}: {summary['images']} images, {len(summary['cut_outs'])} "
            f"cut-outs on {summary['backgrounds']['photos']} photos, splits {summary['splits']}"
        )

    run_command(command, json_output, render)


@app.command("restore")
def dataset_restore(
    dataset: Annotated[
        Path,
        typer.Option(
            "--dataset",
            file_okay=False,
            help="A photo dataset whose photos are not committed (datasets/real_dev).",
        ),
    ],
    sources: Annotated[
        Path,
        typer.Option(
            "--sources",
            file_okay=False,
            help="A folder of clones of the repositories its manifest names, each as NAME, "
            "OWNER+NAME or OWNER/NAME (git clone https://github.com/OWNER/NAME).",
        ),
    ],
    reserved: Annotated[
        Path | None,
        typer.Option(
            "--reserved", dir_okay=False, help="The reserved-photo list (as `dataset photos`)."
        ),
    ] = None,
    json_output: JsonOption = False,
) -> None:
    """Put a photo dataset's photographs back from local clones of their sources: the project
    commits the labels and the manifest (source, commit, path, sha256, licence), not other
    people's photos. Each file is checked against its sha256; nothing is downloaded. Exits 1
    when a photo could not be restored."""
    missing: dict[str, str] = {}

    def command() -> dict:
        from spotgrasp.perception.datasets.photo_restore import restore_photos
        from spotgrasp.perception.datasets.photos import ReservedPhotos

        with progress_bar("restore photos") as advance:
            report = restore_photos(
                dataset, sources, reserved=ReservedPhotos.load(reserved), progress=advance
            )
        missing.update(report.missing)
        return {
            "dataset": str(dataset),
            "restored": len(report.restored),
            "present": len(report.present),
            "missing": report.missing,
        }

    def render(summary: dict) -> str:
        lines = [
            f"{summary['dataset']}: {summary['restored']} photos restored, "
            f"{summary['present']} already there, {len(summary['missing'])} missing"
        ]
        lines += [f"  {image_id}: {why}" for image_id, why in summary["missing"].items()]
        return "\n".join(lines)

    run_command(command, json_output, render)
    if missing:
        raise typer.Exit(1)
