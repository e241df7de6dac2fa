"""The `spotgrasp` command line: thin commands over the library.

Each command parses its options, loads the scene, calls one library function and prints. Heavy
libraries are imported inside the commands so that `--help` stays fast. Bad input is one line on
stderr and exit code 2; with `--json` stdout holds exactly one JSON object.
"""

from __future__ import annotations

import logging
import sys
from typing import Annotated

import typer

from spotgrasp.cli import (
    bench_commands,
    dataset_commands,
    perception_commands,
    run_commands,
    spot_commands,
)

app = typer.Typer(
    name="spotgrasp",
    help="Dynamic grasping with a simulated Spot + Kinova Gen3.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
app.add_typer(run_commands.app)
app.add_typer(perception_commands.app)
app.add_typer(dataset_commands.app, name="dataset")
app.add_typer(spot_commands.app)
app.add_typer(
    bench_commands.app,
    name="bench",
    help="Benchmarks: write JSON and a Markdown table under --out. Without a subcommand: the "
    "dynamic-grasp benchmark.",
)


@app.callback()
def spotgrasp(
    verbose: Annotated[
        bool, typer.Option("--verbose", "-v", help="Log details too (pybullet's own lines).")
    ] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Log warnings only.")] = False,
) -> None:
    """Dynamic grasping with a simulated Spot + Kinova Gen3: scenes, perception, planning, grasps.

    Every command that runs a scene takes --scene FILE.yaml; --record FILE.rrd logs it to Rerun.
    """
    level = logging.DEBUG if verbose else logging.WARNING if quiet else logging.INFO
    logging.basicConfig(level=level, format="%(message)s", stream=sys.stderr)
