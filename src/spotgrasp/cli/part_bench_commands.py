"""`spotgrasp bench sim | planning | localise | localise-edges | shape-fit | grasp-map |
detection`: the benchmarks of the parts (the simulator, the planner, the localiser, the
stationary grasp, the detectors), each a command that bench_commands.py registers."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Annotated

import typer

from spotgrasp.cli.common import (
    JsonOption,
    OutOption,
    UsageError,
    load_scene_option,
    progress_bar,
    run_command,
)
from spotgrasp.cli.run_commands import perceiver
from spotgrasp.files import write_report


def bench_sim(
    scene: Annotated[Path, typer.Option("--scene", help="Scene YAML file.")] = Path(
        "configs/scene.yaml"
    ),
    duration: Annotated[
        float, typer.Option("--duration", min=0.5, help="Simulated seconds per run.")
    ] = 4.0,
    out: OutOption = Path("bench/results"),
    json_output: JsonOption = False,
) -> None:
    """Real-time factor with all cameras off, at 5 Hz and at 15 Hz, for each renderer."""

    def command() -> dict:
        config = load_scene_option(scene, None)
        from spotgrasp.bench.sim_speed import bench_sim_speed, sim_speed_table

        report = bench_sim_speed(
            config, duration=duration, progress=lambda m: logging.info("bench: %s", m)
        )
        files = write_report(report, sim_speed_table(report), out, "sim_speed")
        return {**report, "files": [str(f) for f in files]}

    def render(report: dict) -> str:
        from spotgrasp.bench.sim_speed import sim_speed_table

        return sim_speed_table(report) + "\nwritten: " + ", ".join(report["files"])

    run_command(command, json_output, render)


def bench_planning_command(
    targets: Annotated[
        int, typer.Option("--targets", min=1, help="Random reachable targets.")
    ] = 200,
    seed: Annotated[int, typer.Option("--seed", min=0, help="Seed of the targets.")] = 0,
    planner: Annotated[str, typer.Option("--planner", help="OMPL planner name.")] = "RRTConnect",
    out: OutOption = Path("bench/results"),
    json_output: JsonOption = False,
) -> None:
    """IK + OMPL planning time and success over random reachable targets in front of Spot."""

    def command() -> dict:
        from spotgrasp.planning.motion import PLANNERS

        if planner not in PLANNERS:
            raise UsageError(
                f"--planner: unknown planner '{planner}' (choose from {', '.join(PLANNERS)})"
            )
        from spotgrasp.bench.grasp import bench_planning, planning_table
        from spotgrasp.provenance import machine_info

        report = {**bench_planning(targets, seed=seed, planner=planner), **machine_info()}
        files = write_report(report, planning_table(report), out, "planning")
        return {**report, "files": [str(f) for f in files]}

    def render(report: dict) -> str:
        from spotgrasp.bench.grasp import planning_table

        return planning_table(report) + "\nwritten: " + ", ".join(report["files"])

    run_command(command, json_output, render)


def bench_localise(
    scenes: Annotated[int, typer.Option("--scenes", min=1, help="Scenes per distance.")] = 10,
    draws: Annotated[int, typer.Option("--draws", min=1, help="Noise draws per scene.")] = 100,
    fused_scenes: Annotated[int, typer.Option("--fused-scenes", min=1)] = 20,
    boxes: Annotated[
        str, typer.Option("--boxes", help="oracle (masks: localisation alone) or trained.")
    ] = "oracle",
    seed: Annotated[int, typer.Option("--seed", min=0)] = 0,
    out: OutOption = Path("bench/results"),
    json_output: JsonOption = False,
) -> None:
    """Localisation error and spread vs distance per camera, and fused (the report's Table 5.3)."""

    def command() -> dict:
        if boxes not in ("oracle", "trained"):
            raise UsageError(f"--boxes: expected oracle or trained, got '{boxes}'")
        from spotgrasp.bench.localisation import bench_localisation, localisation_table
        from spotgrasp.perception.detection.oracle import ORACLE_BOXES
        from spotgrasp.provenance import machine_info
        from spotgrasp.tasks.perceive import trained_boxes

        source = ORACLE_BOXES if boxes == "oracle" else trained_boxes()
        report = bench_localisation(
            scenes=scenes,
            draws=draws,
            fused_scenes=fused_scenes,
            seed=seed,
            boxes=source,
            progress=lambda m: logging.info("bench: %s", m),
        )
        report = {**report, **machine_info()}
        name = "localisation" if boxes == "oracle" else "localisation_trained"
        files = write_report(report, localisation_table(report), out, name)
        return {**report, "files": [str(f) for f in files]}

    def render(report: dict) -> str:
        from spotgrasp.bench.localisation import localisation_table

        return localisation_table(report) + "\nwritten: " + ", ".join(report["files"])

    run_command(command, json_output, render)


def bench_localise_edges(
    views: Annotated[int, typer.Option("--views", min=1, help="Views of a cut bear.")] = 100,
    seed: Annotated[int, typer.Option("--seed", min=0)] = 0,
    out: OutOption = Path("bench/results"),
    json_output: JsonOption = False,
) -> None:
    """Localisation of a bear cut by the wrist image's border: error and covariance honesty."""

    def command() -> dict:
        from spotgrasp.bench.borders import bench_cut_views, cut_views_table
        from spotgrasp.provenance import machine_info

        report = bench_cut_views(
            views=views, seed=seed, progress=lambda m: logging.info("bench: %s", m)
        )
        report = {**report, **machine_info()}
        files = write_report(report, cut_views_table(report), out, "localisation_edges")
        return {**report, "files": [str(f) for f in files]}

    def render(report: dict) -> str:
        from spotgrasp.bench.borders import cut_views_table

        return cut_views_table(report) + "\nwritten: " + ", ".join(report["files"])

    run_command(command, json_output, render)


def bench_shape_fit(
    scenes: Annotated[int, typer.Option("--scenes", min=1, help="Scenes per distance.")] = 16,
    draws: Annotated[int, typer.Option("--draws", min=1, help="Noise draws per scene.")] = 8,
    seed: Annotated[int, typer.Option("--seed", min=0)] = 100,
    out: OutOption = Path("bench/results"),
    json_output: JsonOption = False,
) -> None:
    """Calibrate the localiser's shape fit: its bias against depth noise and its error, on
    scenes apart from `bench localise`'s."""

    def command() -> dict:
        from spotgrasp.bench.localisation import calibrate_shape_fit, shape_fit_table
        from spotgrasp.provenance import machine_info

        report = calibrate_shape_fit(
            scenes=scenes,
            draws=draws,
            seed=seed,
            progress=lambda m: logging.info("bench: %s", m),
        )
        report = {**report, **machine_info()}
        files = write_report(report, shape_fit_table(report), out, "shape_fit")
        return {**report, "files": [str(f) for f in files]}

    def render(report: dict) -> str:
        from spotgrasp.bench.localisation import shape_fit_table

        return shape_fit_table(report) + "\nwritten: " + ", ".join(report["files"])

    run_command(command, json_output, render)


def bench_grasp_map(
    yaws: Annotated[int, typer.Option("--yaws", min=1, help="Random yaws per grid cell.")] = 2,
    seed: Annotated[int, typer.Option("--seed", min=0)] = 0,
    out: OutOption = Path("bench/results"),
    json_output: JsonOption = False,
) -> None:
    """Stationary-grasp success over a grid of placements around Spot, with the report's pie."""

    def command() -> dict:
        from spotgrasp.bench.grasp import (
            MAP_XS,
            MAP_YS,
            bench_stationary_map,
            map_scene,
            plot_map,
            stationary_map_table,
        )
        from spotgrasp.provenance import machine_info
        from spotgrasp.record import Recorder
        from spotgrasp.tasks.perceive import TRAINED

        report = bench_stationary_map(
            map_scene,
            perceiver(Recorder.disabled()),
            xs=MAP_XS,
            ys=MAP_YS,
            yaws_per_cell=yaws,
            seed=seed,
            progress=lambda m: logging.info("bench: %s", m),
        )
        report = {**report, **machine_info(), "perceiver": TRAINED}
        plot_map(report, out / "stationary_grasp_map.png")
        files = write_report(report, stationary_map_table(report), out, "stationary_grasp_map")
        return {**report, "files": [str(f) for f in files]}

    def render(report: dict) -> str:
        from spotgrasp.bench.grasp import stationary_map_table

        return stationary_map_table(report) + "\nwritten: " + ", ".join(report["files"])

    run_command(command, json_output, render)


def bench_detection_command(
    wrist: Annotated[
        Path | None, typer.Option("--wrist", help="Held-out wrist dataset (test split).")
    ] = Path("datasets/wrist_test"),
    spot: Annotated[
        Path | None, typer.Option("--spot", help="Held-out Spot dataset (test split).")
    ] = Path("datasets/spot_test"),
    dataset: Annotated[
        Path | None,
        typer.Option(
            "--dataset",
            file_okay=False,
            help="Instead: score any PASCAL VOC folder (real photographs too) as `detect "
            "--image` sees it: teddy AP@0.5, recall at the operating point, false bears per "
            "image.",
        ),
    ] = None,
    models: Annotated[
        list[str] | None,
        typer.Option(
            "--model",
            help="With --dataset: a model to score (repeatable; default: photo, wrist and spot).",
        ),
    ] = None,
    split: Annotated[
        str | None,
        typer.Option(
            "--split",
            help="With --dataset: train, val or test (default: test where the folder has "
            "splits, else every annotated image).",
        ),
    ] = None,
    out: OutOption = Path("bench/results"),
    json_output: JsonOption = False,
) -> None:
    """Detector mAP@0.5, recall and precision vs distance, false bears, frames per second; or,
    with --dataset, the real-photo scores of any VOC folder."""

    def command() -> dict:
        if dataset is not None:
            return _bench_photos(dataset, models or ["photo", "wrist", "spot"], split, out)
        if models or split:
            raise UsageError("--model and --split go with --dataset")
        from spotgrasp.perception.detection.evaluate import bench_detection

        datasets = {k: v for k, v in (("wrist", wrist), ("spot", spot)) if v is not None}
        for path in datasets.values():
            if not (path / "ImageSets" / "Main" / "test.txt").is_file():
                raise UsageError(
                    f"{path}: no held-out test split (see `spotgrasp dataset generate --help`)"
                )
        with progress_bar("bench detection") as advance:
            return bench_detection(
                datasets, out, progress=lambda done, total, _losses: advance(done, total)
            )

    def render(report: dict) -> str:
        if "photos" in report:
            from spotgrasp.perception.detection.photo_bench import photo_table

            table = photo_table(report["photos"])
        else:
            from spotgrasp.perception.detection.evaluate import detection_table

            table = detection_table(report["results"])
        return table + "\nwritten: " + ", ".join(report["files"])

    run_command(command, json_output, render)


def _bench_photos(dataset: Path, models: list[str], split: str | None, out: Path) -> dict:
    """`bench detection --dataset`: each model on the folder, into detection_<folder>.json/.md."""
    from spotgrasp.perception.detection.photo_bench import photo_table, score_photos
    from spotgrasp.provenance import machine_info

    if split is None and (dataset / "ImageSets" / "Main" / "test.txt").is_file():
        split = "test"
    with progress_bar(f"bench detection {dataset.name}") as advance:
        results = score_photos(models, dataset, split=split, progress=advance)
    report = {"machine": machine_info(), "photos": results}
    header = (
        f"# Detection on {dataset} ({split or 'every annotated image'})\n\n"
        f"Commit {report['machine']['commit']}, {report['machine']['date']}. Each image through "
        "the whole detector at its own size, as `spotgrasp detect --image` runs it.\n\n"
    )
    name = f"detection_{dataset.resolve().name}"
    files = write_report(report, header + photo_table(results) + "\n", out, name)
    return {**report, "files": [str(f) for f in files]}
