"""The sensitivity benchmark and the physics estimates it varies: the issue's rows, each row's
keys on the benchmark scenes, the `physics` keys validated and reaching pybullet, the defaults
today's modelling, and the command's bad input."""

from __future__ import annotations

import json
import subprocess
import sys
import typing
from pathlib import Path

import numpy as np
import pytest
import yaml

import executor_jobs
from spotgrasp.bench import sensitivity
from spotgrasp.bench.sensitivity import (
    ESTIMATES,
    ROWS,
    Row,
    bench_sensitivity,
    row_scene,
    rows_of,
    sensitivity_table,
)
from spotgrasp.bench.standard import random_scene
from spotgrasp.cli.sensitivity_command import bench_sensitivity_command
from spotgrasp.config import ConfigError, dump_scene, parse_scene
from spotgrasp.executors import ExecutorConfig
from spotgrasp.sim.world import World

REPO = Path(__file__).resolve().parents[1]
PHYSICS = ("pad_friction", "bear_mass", "bear_model")  # the rows this tree's scenes have keys for


def test_the_rows_are_the_issues_rows():
    assert [(row.estimate, row.value) for row in ROWS] == [
        ("compute", "none"),
        ("compute", "onboard"),
        ("compute", "2x onboard"),
        ("sway", "0x"),
        ("sway", "1x"),
        ("sway", "2x"),
        ("tracking_error", "0x"),
        ("tracking_error", "1x"),
        ("tracking_error", "1.5x"),
        ("odometry_drift", "0%"),
        ("odometry_drift", "1%"),
        ("odometry_drift", "2%"),
        ("pad_friction", "0.8"),
        ("pad_friction", "1.0"),
        ("pad_friction", "1.5"),
        ("bear_mass", "0.15 kg"),
        ("bear_mass", "0.25 kg"),
        ("bear_mass", "0.4 kg"),
        ("bear_model", "plush"),
        ("bear_model", "uniform"),
    ]
    names = (
        "compute",
        "sway",
        "tracking_error",
        "odometry_drift",
        "pad_friction",
        "bear_mass",
        "bear_model",
    )
    assert ESTIMATES == names
    assert ROWS[2].keys == {"compute": {"profile": "onboard", "scale": 2.0}}
    assert ROWS[5].keys == {"noise": {"sway": 2.0}}
    assert ROWS[8].keys == {"noise": {"tracking_scale": 1.5}}
    assert ROWS[11].keys == {"noise": {"odometry_drift": 0.02}}


def test_the_commands_help_names_every_estimate():
    only = typing.get_type_hints(bench_sensitivity_command, include_extras=True)["only"]
    help_text = only.__metadata__[0].help
    assert all(name in help_text for name in ESTIMATES), help_text


@pytest.mark.parametrize("row", rows_of(PHYSICS), ids=lambda row: row.label)
def test_a_rows_keys_reach_the_scene_and_nothing_else_changes(row):
    scene = row_scene(row, seed=3, index=1)
    ((section, keys),) = row.keys.items()
    assert {key: getattr(scene.physics, key) for key in keys} == keys
    untouched = dump_scene(random_scene(3, 1))
    changed = dump_scene(scene)
    untouched.pop(section), changed.pop(section)
    assert changed == untouched  # the same objects, seed and noise as the benchmark's scene


def test_a_row_whose_key_the_scene_lacks_fails_naming_it():
    """As compute, sway and tracking_scale rows do until those keys are merged."""
    row = Row("sway", "2x", {"noise": {"swayy": 2.0}})
    with pytest.raises(ConfigError, match=r"^sensitivity row sway=2x: noise.swayy: unknown key$"):
        row_scene(row, seed=0, index=0)


@pytest.mark.parametrize(
    ("physics", "message"),
    [
        ({"pad_friction": 0.0}, "physics.pad_friction: must be > 0.0"),
        ({"bear_mass": "heavy"}, "physics.bear_mass: must be a number"),
        ({"bear_mass": 9.0}, "physics.bear_mass: must be <= 2.0"),
        ({"bear_model": "rigid"}, "physics.bear_model: must be one of 'plush', 'uniform'"),
        ({"pad_frictio": 1.0}, "physics.pad_frictio: unknown key"),
    ],
)
def test_bad_physics_keys_name_their_path(physics, message):
    data = {**dump_scene(random_scene(0, 0)), "physics": physics}
    with pytest.raises(ConfigError, match=f"^<scene>: {message}"):
        parse_scene(data)


def spotgrasp(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "spotgrasp", *args], capture_output=True, text=True, timeout=120
    )


def test_a_bad_physics_key_in_a_scene_file_exits_2_naming_it(tmp_path):
    data = yaml.safe_load((REPO / "configs" / "scene.yaml").read_text())
    data["physics"]["bear_model"] = "rigid"
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(data))
    result = spotgrasp("scene", "--scene", str(bad), "--duration", "0.1")
    assert result.returncode == 2
    assert result.stderr.strip().endswith(
        "physics.bear_model: must be one of 'plush', 'uniform' (got 'rigid')"
    )
    assert len(result.stderr.strip().splitlines()) == 1


def dynamics(world: World) -> dict[str, object]:
    """What pybullet holds for the bear and the finger pads."""
    client, robot = world.sim.client, world.robot
    bear = client.getDynamicsInfo(world.objects["bear"], -1)
    pads = {
        client.getDynamicsInfo(robot.body, robot.links[link])[1]
        for link in ("left_finger_link", "right_finger_link")
    }
    return {
        "bear_mass": bear[0],
        "bear_friction": bear[1],
        "bear_centre_of_mass": np.round(bear[3], 4).tolist(),
        "bear_rolling_friction": bear[6],
        "pad_friction": pads,
    }


# TinyRenderer: an EGL world loaded before torchvision (the command's test) crashes the process
NO_EGL = {"renderer": "tiny"}


def test_the_default_physics_is_todays_modelling_and_each_estimate_reaches_pybullet(make_scene):
    with World(make_scene(sim=NO_EGL), settle=False) as world:
        default = dynamics(world)
    assert default == {  # the catalogue's plush bear and the URDF's pads, as before the keys
        "bear_mass": 0.25,
        "bear_friction": 1.2,
        "bear_centre_of_mass": [0.0, 0.03, -0.06],  # low and towards the legs
        "bear_rolling_friction": pytest.approx(0.03),
        "pad_friction": {1.5},
    }
    physics = {"pad_friction": 0.8, "bear_mass": 0.4, "bear_model": "uniform"}
    with World(make_scene(sim=NO_EGL, physics=physics), settle=False) as world:
        changed = dynamics(world)
    assert changed["bear_mass"] == 0.4 and changed["pad_friction"] == {0.8}
    assert changed["bear_rolling_friction"] == 0.0 and changed["bear_friction"] == 1.2
    # the hulls' own centroid at uniform density, as computed from the mesh by hand
    assert changed["bear_centre_of_mass"] == pytest.approx([0.0018, 0.0069, -0.0232], abs=2e-4)


class CutOff(Exception):
    """The run is stopped part way, as a Ctrl-C or a lost machine would."""


def fake_run(monkeypatch, trial, **options) -> dict:
    monkeypatch.setattr(sensitivity, "_run_one", trial)
    estimates = ("pad_friction", "bear_mass")
    return bench_sensitivity(
        scenes=2, estimates=estimates, executor=ExecutorConfig(workers=1), **options
    )


def test_each_row_runs_its_own_scenes_and_the_modelled_rows_share_trials(monkeypatch, tmp_path):
    trials_file = tmp_path / "sensitivity.trials.jsonl"

    def stop_after_three(done: int, total: int) -> None:
        if done == 3:
            raise CutOff

    with pytest.raises(CutOff):
        fake_run(
            monkeypatch,
            executor_jobs.fake_sensitivity_trial,
            trials_file=trials_file,
            progress=stop_after_three,
        )
    report = fake_run(monkeypatch, executor_jobs.fake_sensitivity_trial, trials_file=trials_file)
    rows = {(r["estimate"], r["value"]): r for r in report["rows"]}
    assert len(rows) == 6 and all(r["trials"] == 2 for r in rows.values())
    # pad friction 1.5 and a 0.25 kg bear are both the benchmark's own scenes: 5 scenes x 2
    assert len(report["trials"]) == 10 and report["resumed"] == 3
    modelled = [key for key, r in rows.items() if r["as_modelled"]]
    assert modelled == [("pad_friction", "1.5"), ("bear_mass", "0.25 kg")]
    assert rows["pad_friction", "0.8"]["successes"] == 0  # the worker saw the row's friction
    assert rows["pad_friction", "0.8"]["failures"] == {"slipped": 2}
    assert rows["pad_friction", "1.0"]["successes"] == 2
    assert rows["bear_mass", "0.15 kg"]["grasp_time_median_s"] == pytest.approx(7.0)
    assert rows["bear_mass", "0.4 kg"]["failures"] == {
        "error: ValueError: the 0.4 kg bear breaks scene 1": 1
    }
    assert report["retried"] == 1
    table = sensitivity_table({**report, **PROVENANCE})
    assert "| pad_friction | 1.5 * | 2/2 (100.0%) | 34.2%-100.0% | 8.00 s | - |" in table
    assert "| bear_mass | 0.4 kg | 1/2 (50.0%)" in table


PROVENANCE = {"processor": "cpu", "cpus": 2, "load_average_1min": 0.0, "commit": "c", "date": "d"}


def test_the_command_writes_json_markdown_and_a_plot_with_provenance(monkeypatch, tmp_path):
    from typer.testing import CliRunner

    from spotgrasp.cli import app

    monkeypatch.setattr(sensitivity, "_run_one", executor_jobs.fake_sensitivity_trial)
    options = ["bench", "sensitivity", "--scenes", "1", "--only", "bear_model", "--seed", "4"]
    result = CliRunner().invoke(app, [*options, "--workers", "1", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    report = json.loads((tmp_path / "sensitivity.json").read_text())
    assert report["seed"] == 4 and report["commit"] and report["processor"]
    assert [r["value"] for r in report["rows"]] == ["plush", "uniform"]
    assert "--only bear_model" in (tmp_path / "sensitivity.md").read_text()
    assert (tmp_path / "sensitivity.png").stat().st_size > 0
    again = CliRunner().invoke(app, [*options, "--out", str(tmp_path)])
    assert again.exit_code == 2 and "pass --resume" in again.output


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--only", "friction"], "--only: expected some of compute, sway,"),
        (["--scenes", "0"], "--scenes"),
        (["--address", "localhost:1"], "--address"),
        (["--executor", "slurm"], "--executor"),
    ],
    ids=["unknown-estimate", "no-scenes", "address-without-ray", "unknown-executor"],
)
def test_bad_options_exit_2(args, message, tmp_path):
    result = spotgrasp("bench", "sensitivity", *args, "--out", str(tmp_path))
    assert result.returncode == 2
    assert message in result.stderr
    assert "Traceback" not in result.stderr
