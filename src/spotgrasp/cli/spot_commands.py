"""`spotgrasp serve-spot`: the simulation served as Spot's gRPC services until interrupted; and
`bench spot-sdk`, the grasp over it beside the in-process one."""

from __future__ import annotations

import functools
import json
import logging
import os
import signal
import sys
import threading
from pathlib import Path
from typing import Annotated, TextIO

import typer

from spotgrasp.cli.common import (
    JsonOption,
    OutOption,
    SceneOption,
    SeedOption,
    UsageError,
    fail,
    load_scene_option,
    native_output_to_stderr,
    run_command,
)

app = typer.Typer()
PEM_CERTIFICATE = b"-----BEGIN CERTIFICATE-----"
SIGNAL_POLL = 0.2  # s between the main thread's wake-ups while serving, for a signal's handler


def write_certificate(path: Path, certificate: bytes) -> None:
    """Write via a temporary file; replace only a certificate (an earlier serve-spot's)."""
    if path.exists() and not path.read_bytes().startswith(PEM_CERTIFICATE):
        raise UsageError(f"--cert-out: '{path}' exists and is not a certificate; not replacing it")
    temporary = path.with_name(path.name + ".tmp")
    temporary.write_bytes(certificate)
    os.replace(temporary, path)


@app.command("serve-spot")
def serve_spot(
    scene: SceneOption,
    port: Annotated[
        int, typer.Option("--port", min=0, max=65535, help="TCP port (0: any free one).")
    ] = 0,
    host: Annotated[str, typer.Option("--host", help="Address to listen on.")] = "127.0.0.1",
    cert_out: Annotated[
        Path, typer.Option("--cert-out", help="Where to write the certificate clients load.")
    ] = Path("serve-spot.pem"),
    json_output: Annotated[
        bool, typer.Option("--json", help="Announce the port and certificate as one JSON line.")
    ] = False,
    seed: SeedOption = None,
) -> None:
    """Serve the scene's simulation as Spot's gRPC services (auth, directory, time sync, lease,
    e-stop, robot state, robot command, image) and the simulator's own (arm, clock, judge),
    until interrupted. The test account is BOSDYN_CLIENT_USERNAME / BOSDYN_CLIENT_PASSWORD."""
    logging.basicConfig(level=logging.INFO, format="%(message)s", stream=sys.stderr)
    import spotgrasp.sim  # noqa: F401 - pybullet's import banner, caught (sim/native_output.py)
    from spotgrasp.config import ConfigError
    from spotgrasp.spot.session import SpotUnavailable, credentials

    with native_output_to_stderr() as out:
        try:
            config = load_scene_option(scene, seed)
            username, password = credentials()
            from spotgrasp.spot.server import Account, serve

            server = serve(
                config,
                Account(username, password),
                port=port,
                host=host,
                on_event=functools.partial(_announce, out, json_output),
            )
        except (ConfigError, UsageError, SpotUnavailable, OSError) as error:
            raise fail(str(error)) from None
        try:
            write_certificate(cert_out, server.certificate)
        except UsageError as error:
            server.stop()
            raise fail(str(error)) from None
        done = threading.Event()
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, lambda *_: done.set())
        ready = {"host": host, "port": server.port, "cert": str(cert_out), "scene": config.name}
        if json_output:
            out.write(json.dumps(ready) + "\n")
        else:
            out.write(f"serving scene {config.name} as Spot on {host}:{server.port} ({cert_out})\n")
        out.flush()
        # Python runs a signal's handler on the main thread only between bytecodes: a SIGTERM
        # the kernel hands to one of gRPC's threads never woke a main thread blocked for good
        # in done.wait() (3 of 116 connection-cut trials hung so); waking it now and then lets
        # the handler run
        while not done.wait(SIGNAL_POLL):
            pass
        server.stop()


def _announce(out: TextIO, json_output: bool, event: dict) -> None:
    """What follows a link fault on purpose (the scene's `faults`), a line each."""
    line = json.dumps(event) if json_output else " ".join(f"{k}={v}" for k, v in event.items())
    out.write(line + "\n")
    out.flush()


def bench_spot_sdk_command(
    scenes: Annotated[int, typer.Option("--scenes", min=1, help="Benchmark scenes.")] = 3,
    seed: Annotated[int, typer.Option("--seed", min=0, help="Seed of the scenes.")] = 0,
    out: OutOption = Path("bench/results"),
    json_output: JsonOption = False,
) -> None:
    """The continuous grasp in-process and over serve-spot on the same scenes: same success,
    grasp times, and every call's round trip (bench/results/spot_sdk.json, .md)."""

    def command() -> dict:
        from spotgrasp.bench.spot_sdk import bench_spot_sdk, spot_sdk_table
        from spotgrasp.files import write_report
        from spotgrasp.provenance import machine_info

        report = {**bench_spot_sdk(scenes=scenes, seed=seed), **machine_info()}
        files = write_report(report, spot_sdk_table(report), out, "spot_sdk")
        return {**report, "files": [str(f) for f in files]}

    def render(report: dict) -> str:
        from spotgrasp.bench.spot_sdk import spot_sdk_table

        return spot_sdk_table(report) + "\nwritten: " + ", ".join(report["files"])

    run_command(command, json_output, render)
