"""`spotgrasp bench ...`: benchmarks that write JSON and a Markdown table under --out."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from spotgrasp.cli.common import (
    AddressOption,
    ExecutorOption,
    JsonOption,
    OutOption,
    RecordOption,
    ResumeOption,
    UsageError,
    WorkersOption,
    executor_option,
    load_scene_option,
    progress_bar,
    recorder_option,
    run_command,
    saved_benchmark,
    trials_file_option,
)
from spotgrasp.cli.run_commands import perceiver
from spotgrasp.cli.sensitivity_command import bench_sensitivity_command
from spotgrasp.cli.spot_commands import bench_spot_sdk_command
from spotgrasp.files import write_report, write_text

if TYPE_CHECKING:
    from spotgrasp.config import SceneConfig

app = typer.Typer(invoke_without_command=True)
app.command("sensitivity")(bench_sensitivity_command)
app.command("spot-sdk")(bench_spot_sdk_command)
REPORT = "dynamic_grasp"  # the dynamic benchmark's files under --out: REPORT.json, .md, .png
FamilyOption = Annotated[
    str,
    typer.Option(
        "--family",
        help="Scene family: standard (the earlier tables' scenes) or wide (issue 24's).",
    ),
]


def family_option(family: str) -> str:
    """The --family value, checked."""
    from spotgrasp.bench.dynamic import FAMILIES

    if family not in FAMILIES:
        raise UsageError(f"--family: expected one of {', '.join(FAMILIES)}, got '{family}'")
    return family


@app.callback()
def bench_dynamic_command(
    ctx: typer.Context,
    scenes: Annotated[int, typer.Option("--scenes", min=1, help="Random scenes.")] = 200,
    strategies: Annotated[
        str, typer.Option("--strategies", help="Comma-separated strategies to compare.")
    ] = "sequential,two-stage,continuous",
    seed: Annotated[int, typer.Option("--seed", min=0, help="Seed of the scene set.")] = 0,
    family: FamilyOption = "standard",
    workers: WorkersOption = 2,
    executor: ExecutorOption = "local",
    address: AddressOption = None,
    resume: ResumeOption = False,
    out: OutOption = Path("bench/results"),
    json_output: JsonOption = False,
) -> None:
    """Without a subcommand: the dynamic-grasp benchmark, every strategy on the same random
    scenes of a family (standard: bear 2.5-5 m away; wide: 1.5-6 m, clutter, a box on the way,
    unseen floors and lights, by category), seed tracking error, realistic depth. Subcommands
    measure parts.

    Each trial is appended to OUT/dynamic_grasp.trials.jsonl as it finishes; --resume
    continues from them."""
    if ctx.invoked_subcommand is not None:
        return

    def command() -> dict:
        from spotgrasp.tasks.dynamic_grasp import STRATEGIES

        chosen = [s.strip() for s in strategies.split(",") if s.strip()]
        unknown = [s for s in chosen if s not in STRATEGIES]
        if unknown or not chosen:
            raise UsageError(
                f"--strategies: expected some of {', '.join(STRATEGIES)}, got '{strategies}'"
            )
        config = executor_option(executor, workers, address)
        chosen_family = family_option(family)
        trials_file = trials_file_option(out, REPORT, resume=resume, what="dynamic-grasp")
        from spotgrasp.bench.dynamic import bench_dynamic, dynamic_table, plot_dynamic

        with progress_bar(f"{scenes} scenes x {len(chosen)} strategies") as advance:
            return saved_benchmark(
                out,
                REPORT,
                trials_file,
                table=dynamic_table,
                plot=plot_dynamic,
                run=lambda save: bench_dynamic(
                    scenes=scenes,
                    strategies=chosen,
                    seed=seed,
                    family=chosen_family,
                    executor=config,
                    trials_file=trials_file,
                    progress=advance,
                    checkpoint=save,
                ),
            )

    def render(report: dict) -> str:
        from spotgrasp.bench.dynamic import dynamic_table

        return dynamic_table(report) + "\nwritten: " + ", ".join(report["files"])

    run_command(command, json_output, render)


@app.command("scene")
def bench_scene(
    index: Annotated[
        int, typer.Argument(min=0, help="The trial's scene number (`scene` in dynamic_grasp.json).")
    ],
    seed: Annotated[int, typer.Option("--seed", min=0, help="Seed of the scene set.")] = 0,
    family: FamilyOption = "standard",
    out: Annotated[
        Path | None,
        typer.Option(
            "--out", dir_okay=False, help="Scene file to write [bench_SEED_INDEX.yaml, wide_...]."
        ),
    ] = None,
    strategy: Annotated[
        str, typer.Option("--strategy", help="With --record: the trial's strategy.")
    ] = "continuous",
    record: RecordOption = None,
    json_output: JsonOption = False,
) -> None:
    """Write one scene of the dynamic benchmark as a scene file, to replay its trial with
    `spotgrasp grasp-dynamic --scene FILE --strategy S --record FILE.rrd`; or, with --record,
    run that trial here as the benchmark did (shipped detectors) and record it (the scene
    file then only if --out is given)."""

    def command() -> dict:
        from spotgrasp.bench.dynamic import family_scene
        from spotgrasp.config import scene_yaml
        from spotgrasp.tasks.dynamic_grasp import STRATEGIES

        if strategy not in STRATEGIES:
            raise UsageError(
                f"--strategy: expected one of {', '.join(STRATEGIES)}, got '{strategy}'"
            )
        scene = family_scene(family_option(family), seed, index)
        path = out or (None if record else Path(f"{scene.name}.yaml"))
        if path is not None and path.exists():
            raise UsageError(f"--out: {path} exists; choose a new file name")
        result: dict = {"scene": scene.name, "file": None if path is None else str(path)}
        if path is not None:
            write_text(path, scene_yaml(scene))
        if record is not None:
            result["trial"] = _record_trial(scene, index, strategy, record)
        return result

    def render(result: dict) -> str:
        if "trial" in result:
            trial = result["trial"]
            outcome = "lifted" if trial["success"] else f"failed: {trial['failure']}"
            return (
                f"scene {trial['scene']} ({strategy}): {outcome}; recording: {trial['recording']}"
            )
        return (
            f"wrote {result['file']}; replay a trial with: spotgrasp grasp-dynamic "
            f"--scene {result['file']} --strategy continuous --record {result['scene']}.rrd"
        )

    run_command(command, json_output, render)


def _record_trial(scene: SceneConfig, index: int, strategy: str, record: Path) -> dict:
    from spotgrasp.bench.dynamic import run_trial
    from spotgrasp.tasks.perceive import TrainedDetectors

    with recorder_option(record, spawn=False) as recorder:
        return {"scene": index, **run_trial(scene, strategy, TrainedDetectors(), recorder=recorder)}


@app.command("sim")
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


@app.command("planning")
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


@app.command("localise")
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


@app.command("localise-edges")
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


@app.command("shape-fit")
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


@app.command("grasp-map")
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


@app.command("detection")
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
