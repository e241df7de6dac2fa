"""`spotgrasp bench ...`: benchmarks that write JSON and a Markdown table under --out."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, get_args

import typer

from spotgrasp.cli import part_bench_commands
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
    progress_bar,
    recorder_option,
    run_command,
    saved_benchmark,
    trials_file_option,
)
from spotgrasp.cli.sensitivity_command import bench_sensitivity_command
from spotgrasp.cli.spot_commands import bench_spot_sdk_command
from spotgrasp.files import write_text

if TYPE_CHECKING:
    from spotgrasp.config import SceneConfig

app = typer.Typer(invoke_without_command=True)
app.command("sensitivity")(bench_sensitivity_command)
app.command("spot-sdk")(bench_spot_sdk_command)
app.command("sim")(part_bench_commands.bench_sim)
app.command("planning")(part_bench_commands.bench_planning_command)
app.command("localise")(part_bench_commands.bench_localise)
app.command("localise-edges")(part_bench_commands.bench_localise_edges)
app.command("shape-fit")(part_bench_commands.bench_shape_fit)
app.command("grasp-map")(part_bench_commands.bench_grasp_map)
app.command("detection")(part_bench_commands.bench_detection_command)
REPORT = "dynamic_grasp"  # the dynamic benchmark's files under --out: REPORT.json, .md, .png
FAULTS_REPORT = "faults"  # the faults benchmark's
FamilyOption = Annotated[
    str,
    typer.Option(
        "--family",
        help="Scene family: standard (the earlier tables' scenes), wide (issue 24's) or "
        "moving (the standard scenes with the bear carried 0.05-0.4 m/s).",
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
    compute: Annotated[
        str,
        typer.Option(
            "--compute",
            help="What the robot's computers charge on the simulated clock: onboard (their "
            "latencies), measured (the wall time here) or none.",
        ),
    ] = "onboard",
    faults: Annotated[
        str | None,
        typer.Option(
            "--faults",
            metavar="NAME[,NAME...]",
            help="Run under faults on purpose, one per row (standard family; all: every "
            "fault; none: a row without): frames_dropped, frame_blackout, detector_miss, "
            "depth_blackout, command_lost, latency_spike, stumble, lease_taken, "
            "connection_cut (docs/faults.md).",
        ),
    ] = None,
    workers: WorkersOption = 2,
    executor: ExecutorOption = "local",
    address: AddressOption = None,
    resume: ResumeOption = False,
    out: OutOption = Path("bench/results"),
    json_output: JsonOption = False,
) -> None:
    """Without a subcommand: the dynamic-grasp benchmark, every strategy on the same random
    scenes of a family (standard: bear 2.5-5 m away; wide: 1.5-6 m, clutter, a box on the way,
    unseen floors and lights, by category), seed tracking error, realistic depth. With
    --faults, the standard scenes under each fault in turn. Subcommands measure parts.

    Each trial is appended to OUT/dynamic_grasp.trials.jsonl (OUT/faults.trials.jsonl) as it
    finishes; --resume continues from them."""
    if ctx.invoked_subcommand is not None:
        return

    def command() -> dict:
        from spotgrasp.strategies import STRATEGIES

        chosen = [s.strip() for s in strategies.split(",") if s.strip()]
        unknown = [s for s in chosen if s not in STRATEGIES]
        if unknown or not chosen:
            raise UsageError(
                f"--strategies: expected some of {', '.join(STRATEGIES)}, got '{strategies}'"
            )
        from spotgrasp.config import ComputeProfile

        profiles = get_args(ComputeProfile)
        if compute not in profiles:
            raise UsageError(f"--compute: expected one of {', '.join(profiles)}, got '{compute}'")
        config = executor_option(executor, workers, address)
        chosen_family = family_option(family)
        if faults is not None:
            if chosen_family != "standard":
                raise UsageError("--faults: runs on the standard family; leave --family out")
            return _bench_faults(
                faults_option(faults), chosen, scenes, seed, compute, config, out, resume
            )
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
                    compute=compute,
                    executor=config,
                    trials_file=trials_file,
                    progress=advance,
                    checkpoint=save,
                ),
            )

    def render(report: dict) -> str:
        from spotgrasp.bench.dynamic import dynamic_table
        from spotgrasp.bench.faults import faults_table

        table = faults_table if report.get("benchmark") == "faults" else dynamic_table
        return table(report) + "\nwritten: " + ", ".join(report["files"])

    run_command(command, json_output, render)


def faults_option(text: str) -> list[str]:
    """The --faults value: names in order ("all": every fault), checked."""
    from spotgrasp.bench.faults import BASELINE, FAULT_NAMES

    names = [n.strip() for n in text.split(",") if n.strip()]
    chosen = list(dict.fromkeys(FAULT_NAMES if names == ["all"] else names))
    unknown = [n for n in chosen if n not in (BASELINE, *FAULT_NAMES)]
    if unknown or not chosen:
        raise UsageError(
            f"--faults: expected 'all' or some of {BASELINE}, {', '.join(FAULT_NAMES)}, "
            f"got '{text}'"
        )
    return chosen


def _bench_faults(
    faults: list[str],
    strategies: list[str],
    scenes: int,
    seed: int,
    compute: str,
    config,
    out: Path,
    resume: bool,
) -> dict:
    """`bench --faults`: its trials, report and files (FAULTS_REPORT under --out)."""
    from spotgrasp.bench.faults import bench_faults, faults_table, plot_faults

    trials_file = trials_file_option(out, FAULTS_REPORT, resume=resume, what="faults")
    rows = len(faults) * len(strategies)
    with progress_bar(f"{scenes} scenes x {rows} fault rows") as advance:
        return saved_benchmark(
            out,
            FAULTS_REPORT,
            trials_file,
            table=faults_table,
            plot=plot_faults,
            run=lambda save: bench_faults(
                scenes=scenes,
                faults=faults,
                strategies=strategies,
                seed=seed,
                compute=compute,
                executor=config,
                trials_file=trials_file,
                progress=advance,
                checkpoint=save,
            ),
        )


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
        from spotgrasp.strategies import STRATEGIES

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
