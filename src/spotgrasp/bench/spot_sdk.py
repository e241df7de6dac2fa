"""`spotgrasp bench spot-sdk`: the continuous grasp on benchmark scenes in-process and over
serve-spot (a separate process, bosdyn-client over TLS on localhost), side by side: whether both
succeed, their grasp times, and what each kind of call costs in wall time.

The two runs of a scene are not bit-identical: odometry and camera poses cross the wire as
protobuf doubles and are re-composed by the SDK's frame helpers (a last-bit difference), and a
closed loop over a chaotic contact problem amplifies it. Success is the comparison that holds.
"""

from __future__ import annotations

import json
import os
import secrets
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from spotgrasp.bench.dynamic import run_trial
from spotgrasp.bench.standard import random_scene
from spotgrasp.config import SceneConfig, scene_yaml
from spotgrasp.perception.types import DetectFn
from spotgrasp.provenance import machine_line
from spotgrasp.spot.backend import RoundTrips, SpotAddress

STRATEGY = "continuous"
SERVER_EXIT = 30.0  # s for serve-spot to stop on SIGTERM before it is killed


def served_trial(
    scene: SceneConfig,
    round_trips: RoundTrips | None = None,
    *,
    strategy: str = STRATEGY,
    detect: DetectFn | None = None,
) -> dict:
    """One trial over serve-spot, started for it in its own process with a fresh account.
    Where the scene cuts the link on purpose (its `faults`), the record's `link_fault` says
    what followed: how long after the fault the run had ended and its session closed, the
    commands Spot received after it, and whether and why Spot stopped."""
    from spotgrasp.deploy import grasp_over_spot
    from spotgrasp.tasks.perceive import TrainedDetectors

    account = ("bench", secrets.token_hex(8))
    env = {**os.environ, "BOSDYN_CLIENT_USERNAME": account[0], "BOSDYN_CLIENT_PASSWORD": account[1]}
    with tempfile.TemporaryDirectory() as folder:
        scene_file, cert = Path(folder) / "scene.yaml", Path(folder) / "spot.pem"
        scene_file.write_text(scene_yaml(scene))
        command = [sys.executable, "-m", "spotgrasp", "serve-spot", "--scene", str(scene_file)]
        server = subprocess.Popen(
            [*command, "--cert-out", str(cert), "--json"],
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
            env=env,
        )
        try:
            ready = json.loads(server.stdout.readline() or "{}")
            if "port" not in ready:
                raise RuntimeError("serve-spot did not start")
            address = SpotAddress("127.0.0.1", ready["port"], str(cert))
            result = grasp_over_spot(
                address,
                scene,
                strategy=strategy,
                detect=TrainedDetectors() if detect is None else detect,
                account=account,
                round_trips=round_trips,
            )
            ended = time.time()
        finally:
            told, exited = _stop(server)
    events = [json.loads(line) for line in told.splitlines() if line.strip()]
    return {**result.to_json(), **_link_fault(events, ended, exited)}


def _stop(server: subprocess.Popen) -> tuple[str, str]:
    """Stop serve-spot, leaving nothing running: what it told on stdout, and how it exited
    ("terminated", or "killed" when SIGTERM did not end it within SERVER_EXIT: seed 20261227's
    faults run met serve-spot processes that hung on exit after a connection cut)."""
    server.terminate()
    try:
        return server.communicate(timeout=SERVER_EXIT)[0], "terminated"
    except subprocess.TimeoutExpired:
        server.kill()
        return server.communicate()[0], "killed"


def _link_fault(events: list[dict], ended: float, exited: str) -> dict:
    """What serve-spot told of a link fault and what followed it (nothing if none struck), and
    how serve-spot exited."""
    struck = next((e for e in events if "fault" in e), None)
    if struck is None:
        return {}
    at = struck["wall_time"]
    stops = [e for e in events if "stopped" in e]
    return {
        "link_fault": {
            "fault": struck["fault"],
            "sim_time_s": struck["sim_time"],
            "ended_after_s": round(ended - at, 3),
            "commands_after": sum("command" in e for e in events),
            "spot_stopped": stops[0]["stopped"] if stops else None,
            "stopped_after_s": round(stops[0]["wall_time"] - at, 3) if stops else None,
            "server_exit": exited,
        }
    }


def bench_spot_sdk(*, scenes: int, seed: int) -> dict:
    """In-process and served continuous grasps on `scenes` benchmark scenes of `seed`."""
    from spotgrasp.tasks.perceive import TrainedDetectors

    detect = TrainedDetectors()
    round_trips = RoundTrips()
    trials = []
    for index in range(scenes):
        scene = random_scene(seed, index)
        started = time.perf_counter()
        local = run_trial(scene, STRATEGY, detect)
        local_wall = time.perf_counter() - started
        started = time.perf_counter()
        served = served_trial(scene, round_trips)
        served_wall = time.perf_counter() - started
        trials.append(
            {
                "scene": index,
                "distance_m": local["distance_m"],
                "in_process": _brief(local, local_wall),
                "serve_spot": _brief(served, served_wall),
            }
        )
    agree = sum(t["in_process"]["success"] == t["serve_spot"]["success"] for t in trials)
    return {
        "strategy": STRATEGY,
        "seed": seed,
        "scenes": scenes,
        "same_success": agree,
        "successes": {
            "in_process": sum(t["in_process"]["success"] for t in trials),
            "serve_spot": sum(t["serve_spot"]["success"] for t in trials),
        },
        "round_trips": round_trips.summary(),
        "trials": trials,
    }


def _brief(result: dict, wall: float) -> dict:
    return {
        "success": result["success"],
        "failure": result["failure"],
        "grasp_time_s": result["grasp_time_s"],
        "wall_s": round(wall, 1),
    }


def spot_sdk_table(report: dict) -> str:
    """The report as Markdown: one row per scene, then the calls' round trips."""
    lines = [
        f"# The continuous grasp in-process and over serve-spot (seed {report['seed']})",
        "",
        machine_line(report),
        f"`spotgrasp bench spot-sdk --scenes {report['scenes']} --seed {report['seed']}`: "
        "the dynamic benchmark's scenes, everything on as there (compute charged on the "
        "simulated clock, sway, tracking error).",
        "",
        f"Same success on {report['same_success']} of {report['scenes']} scenes; successes "
        f"{report['successes']['in_process']} in-process, {report['successes']['serve_spot']} "
        "over serve-spot.",
        "",
        "| scene | distance (m) | in-process | grasp time (s) | wall (s) | serve-spot | "
        "grasp time (s) | wall (s) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for t in report["trials"]:
        a, b = t["in_process"], t["serve_spot"]
        lines.append(
            f"| {t['scene']} | {t['distance_m']:.2f} | {_outcome(a)} | {a['grasp_time_s']} | "
            f"{a['wall_s']} | {_outcome(b)} | {b['grasp_time_s']} | {b['wall_s']} |"
        )
    lines += ["", "| call | calls | median (ms) | p90 (ms) |", "| --- | --- | --- | --- |"]
    for method, row in report["round_trips"].items():
        lines.append(f"| {method} | {row['calls']} | {row['median_ms']} | {row['p90_ms']} |")
    return "\n".join(lines) + "\n"


def _outcome(run: dict) -> str:
    return "success" if run["success"] else f"failed: {run['failure']}"
