"""`spotgrasp bench sensitivity`: the continuous strategy with one estimate changed at a time."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from spotgrasp.cli.common import (
    AddressOption,
    ExecutorOption,
    JsonOption,
    OutOption,
    ResumeOption,
    UsageError,
    WorkersOption,
    executor_option,
    progress_bar,
    run_command,
    saved_benchmark,
    trials_file_option,
)

REPORT = "sensitivity"  # its files under --out: REPORT.json, .md, .png, .trials.jsonl


def bench_sensitivity_command(
    scenes: Annotated[int, typer.Option("--scenes", min=1, help="Benchmark scenes per row.")] = 50,
    seed: Annotated[int, typer.Option("--seed", min=0, help="Seed of the scene set.")] = 0,
    only: Annotated[
        list[str] | None,
        typer.Option(
            "--only",
            metavar="NAME",
            help="Vary only this estimate (repeatable): compute, sway, tracking_error, "
            "odometry_drift, pad_friction, bear_mass, bear_model.",
        ),
    ] = None,
    workers: WorkersOption = 2,
    executor: ExecutorOption = "local",
    address: AddressOption = None,
    resume: ResumeOption = False,
    out: OutOption = Path("bench/results"),
    json_output: JsonOption = False,
) -> None:
    """The continuous strategy on the benchmark's scenes with one estimate changed at a time:
    success and median grasp time per value (each estimate's rows in docs/realism.md, Sensitivity).

    Each trial is appended to OUT/sensitivity.trials.jsonl as it finishes; --resume continues
    from them."""

    def command() -> dict:
        from spotgrasp.bench.sensitivity import ESTIMATES

        chosen = list(dict.fromkeys(only or ESTIMATES))
        unknown = [name for name in chosen if name not in ESTIMATES]
        if unknown:
            raise UsageError(
                f"--only: expected some of {', '.join(ESTIMATES)}, got '{', '.join(unknown)}'"
            )
        config = executor_option(executor, workers, address)
        trials_file = trials_file_option(out, REPORT, resume=resume, what="sensitivity")
        from spotgrasp.bench.sensitivity import (
            bench_sensitivity,
            check_rows,
            plot_sensitivity,
            sensitivity_table,
        )

        check_rows(chosen, seed)  # a key this tree lacks: one line now, not after the bar
        with progress_bar(f"{scenes} scenes x {', '.join(chosen)}") as advance:
            return saved_benchmark(
                out,
                REPORT,
                trials_file,
                table=sensitivity_table,
                plot=plot_sensitivity,
                run=lambda save: bench_sensitivity(
                    scenes=scenes,
                    estimates=chosen,
                    seed=seed,
                    executor=config,
                    trials_file=trials_file,
                    progress=advance,
                    checkpoint=save,
                ),
            )

    def render(report: dict) -> str:
        from spotgrasp.bench.sensitivity import sensitivity_table

        return sensitivity_table(report) + "\nwritten: " + ", ".join(report["files"])

    run_command(command, json_output, render)
