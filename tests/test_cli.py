"""The command line as a user meets it: help, bad input, JSON output and recordings."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from spotgrasp.record import recorded_entity_paths, recorded_timelines

REPO = Path(__file__).resolve().parents[1]
DEFAULT_SCENE = REPO / "configs" / "scene.yaml"


def spotgrasp(*args: str) -> subprocess.CompletedProcess:
    """Run the installed command as a user would, in a fresh process."""
    return subprocess.run(
        [sys.executable, "-m", "spotgrasp", *args], capture_output=True, text=True, timeout=300
    )


def test_help_lists_commands_without_loading_heavy_libraries():
    probe = (
        "import sys; from typer.testing import CliRunner; from spotgrasp.cli import app;"
        "r = CliRunner().invoke(app, ['--help']); assert r.exit_code == 0, r.output;"
        "assert 'scene' in r.output;"
        "heavy = {'pybullet', 'torch', 'rerun', 'ompl', 'cv2'} & set(sys.modules);"
        "assert not heavy, heavy"
    )
    subprocess.run([sys.executable, "-c", probe], check=True, timeout=60)


def test_scene_typo_exits_2_naming_the_key(tmp_path):
    data = yaml.safe_load(DEFAULT_SCENE.read_text())
    data["objects"][1]["yawn"] = data["objects"][1].pop("yaw")
    bad = tmp_path / "typo.yaml"
    bad.write_text(yaml.safe_dump(data))
    result = spotgrasp("scene", "--scene", str(bad), "--duration", "0.1")
    assert result.returncode == 2
    assert "objects[1].yawn: unknown key" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert "Traceback" not in result.stderr


@pytest.mark.parametrize(
    ("compute", "message"),
    [
        ({"profile": "fast"}, "compute.profile: must be one of"),
        ({"profile": "onboard", "scael": 2.0}, "compute.scael: unknown key"),
    ],
)
def test_bad_compute_profile_exits_2_naming_the_path(tmp_path, compute, message):
    data = {**yaml.safe_load(DEFAULT_SCENE.read_text()), "compute": compute}
    bad = tmp_path / "compute.yaml"
    bad.write_text(yaml.safe_dump(data))
    result = spotgrasp("grasp-dynamic", "--scene", str(bad), "--strategy", "continuous")
    assert result.returncode == 2
    assert message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--scene", "no/such/scene.yaml"], "no/such/scene.yaml"),
        (["--scene", str(DEFAULT_SCENE), "--goal", "1,2"], "--goal"),
        (["--scene", str(DEFAULT_SCENE), "--record", "out.txt"], "--record"),
    ],
    ids=["missing-file", "bad-goal", "bad-record-suffix"],
)
def test_bad_input_exits_2_with_one_line(args, message):
    result = spotgrasp("scene", *args, "--duration", "0.1")
    assert result.returncode == 2
    assert message in result.stderr and "Traceback" not in result.stderr


def test_scene_json_and_recording(tmp_path):
    rrd = tmp_path / "run.rrd"
    result = spotgrasp(
        "scene", "--scene", str(DEFAULT_SCENE), "--duration", "0.6", "--record", str(rrd), "--json"
    )
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)  # exactly one JSON object, nothing else on stdout
    assert report["recording"] == str(rrd)
    assert report["frames"] == {"wrist": 3, "spot_left": 3, "spot_right": 3}
    assert report["renderer"] in {"egl", "tiny"}
    paths = recorded_entity_paths(rrd)
    expected = {
        "world/robot/base",
        "world/robot/shoulder_link",
        "world/robot/bracelet_link",
        "world/objects/bear",
        "world/plan/base_goal",
    } | {
        f"world/cameras/{c}/{part}"
        for c in ("wrist", "spot_left", "spot_right")
        for part in ("image", "depth")
    }
    assert expected <= paths, expected - paths
    assert {"sim_time", "step"} <= recorded_timelines(rrd)


def test_an_existing_recording_is_replaced_only_by_a_finished_one(tmp_path):
    rrd = tmp_path / "keep.rrd"
    rrd.write_bytes(b"the user's earlier recording")
    result = spotgrasp("scene", "--scene", "missing.yaml", "--record", str(rrd))
    assert result.returncode == 2
    assert rrd.read_bytes() == b"the user's earlier recording"


@pytest.mark.parametrize(
    ("command", "args", "message"),
    [
        ("localise", ["--camera", "nose"], "--camera"),
        ("plan", ["--generator", "magic"], "--generator"),
        ("grasp-static", ["--generator", "magic"], "--generator"),
        ("grasp-dynamic", ["--strategy", "teleport"], "--strategy"),
    ],
)
def test_bad_options_exit_2(command, args, message):
    result = spotgrasp(command, "--scene", str(DEFAULT_SCENE), *args)
    assert result.returncode == 2, result.stderr
    assert message in result.stderr and "Traceback" not in result.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--init", "spot", "--resume"], "pick one"),
        (["--init", "no/such/weights.pt"], "no detector weights"),
        (["--calibrate", "--resume"], "takes no --init or --resume"),
        (["--calibrate"], "no detector weights"),
        (["--score-threshold", "0.35"], "add --calibrate"),
        (["--dataset", "no/such/dataset"], "no/such/dataset is not a VOC dataset"),
    ],
    ids=[
        "init-and-resume",
        "missing-init",
        "calibrate-and-resume",
        "calibrate-nothing",
        "score-threshold-alone",
        "second-dataset-missing",
    ],
)
def test_bad_training_options_exit_2(tmp_path, args, message):
    dataset = REPO / "datasets" / "sample_spot"
    out = tmp_path / "spot.pt"
    result = spotgrasp(
        "train-detector", "--dataset", str(dataset), "--camera", "spot", "--out", str(out), *args
    )
    assert result.returncode == 2, result.stderr
    assert message in result.stderr and "Traceback" not in result.stderr
    assert not out.exists()


@pytest.mark.parametrize("size", ["640", "480x0", "wide"])
def test_bad_dataset_size_exits_2(tmp_path, size):
    out = tmp_path / "voc"
    result = spotgrasp("dataset", "generate", "--out", str(out), "--camera", "spot", "--size", size)
    assert result.returncode == 2, result.stderr
    assert "--size" in result.stderr and "Traceback" not in result.stderr
    assert not out.exists()


def test_a_val_only_dataset_puts_every_image_in_val(tmp_path):
    out = tmp_path / "voc"
    args = ["--out", str(out), "--camera", "spot", "--images", "2", "--size", "96x128"]
    result = spotgrasp("dataset", "generate", *args, "--val-only", "--json")
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["splits"] == {"train": 0, "val": 2, "test": 0}
    again = spotgrasp("dataset", "generate", *args, "--val-only")
    assert again.returncode == 2 and "is not empty" in again.stderr
    resumed = spotgrasp("dataset", "generate", *args, "--val-only", "--resume")
    assert resumed.returncode == 2 and "is a finished dataset" in resumed.stderr
    args[1] = str(tmp_path / "both")
    both = spotgrasp("dataset", "generate", *args, "--val-only", "--test-only")
    assert both.returncode == 2 and "pick one" in both.stderr
    assert not Path(args[1]).exists()


def test_grasp_static_json_lifts_the_bear_in_near_teddy(tmp_path):
    """The whole stationary grasp from the command line: trained detectors, physics judge."""
    rrd = tmp_path / "grasp.rrd"
    scene = REPO / "configs" / "near_teddy.yaml"
    result = spotgrasp("grasp-static", "--scene", str(scene), "--json", "--record", str(rrd))
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["success"], report
    assert report["lift_height_m"] >= 0.10
    assert report["strategy"] == "static" and report["recording"] == str(rrd)
    paths = recorded_entity_paths(rrd)
    assert {"world/plan/grasp", "world/plan/ee_path", "world/estimates/bear"} <= paths
    assert "world/cameras/wrist/detections" in paths


def test_unreachable_bear_is_a_clean_failure():
    """The default scene's bear, 3 m away: the wrist camera sees it, a standing arm cannot
    reach it."""
    result = spotgrasp("grasp-static", "--scene", str(DEFAULT_SCENE), "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["success"] is False
    assert report["failure"] == "unreachable"


def test_grasp_dynamic_json_and_recording(tmp_path):
    """DESIGN §3.3's fields, the time split by phase, and the plan in the recording."""
    rrd = tmp_path / "dynamic.rrd"
    scene = REPO / "configs" / "dynamic_exact.yaml"
    result = spotgrasp(
        "grasp-dynamic",
        "--scene",
        str(scene),
        "--strategy",
        "continuous",
        "--json",
        "--record",
        str(rrd),
    )
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert {"success", "strategy", "grasp_time_s", "lift_height_m", "failure", "recording"} <= set(
        report
    )
    assert report["success"] and report["strategy"] == "continuous"
    assert abs(sum(report["phases"].values()) - report["grasp_time_s"]) < 2.0
    paths = recorded_entity_paths(rrd)
    assert {"world/plan/base_goal", "world/plan/grasp", "world/estimates/bear"} <= paths


def test_a_grasp_prints_no_line_of_pybullet_egl_or_gl():
    """The terminal holds the command's own output: pybullet's and its EGL plugin's banners go
    to the log at DEBUG, shown with -v."""
    result = spotgrasp("grasp-dynamic", "--scene", str(DEFAULT_SCENE), "--strategy", "continuous")
    assert result.returncode == 0, result.stderr
    banners = ("argv[0]", "EGL", "GL_", "pybullet build time", "Destroy", "Vendor", "Renderer")
    for line in (result.stdout + result.stderr).splitlines():
        assert not any(b in line for b in banners), line
    verbose = spotgrasp("-v", "detect", "--scene", str(DEFAULT_SCENE))
    assert verbose.returncode == 0 and "GL_VENDOR" in verbose.stderr


def test_bench_rejects_an_unknown_strategy():
    result = spotgrasp("bench", "--scenes", "1", "--strategies", "sequential,teleport")
    assert result.returncode == 2
    assert "--strategies" in result.stderr and "Traceback" not in result.stderr


def test_a_bench_scene_is_written_as_a_file_that_loads_as_the_same_scene(tmp_path):
    from spotgrasp.bench.standard import random_scene
    from spotgrasp.config import load_scene

    path = tmp_path / "trial.yaml"
    result = spotgrasp("bench", "scene", "102", "--out", str(path))
    assert result.returncode == 0, result.stderr
    assert f"--scene {path}" in result.stdout
    assert load_scene(path) == random_scene(0, 102)
    again = spotgrasp("bench", "scene", "7", "--out", str(path))
    assert again.returncode == 2 and "exists" in again.stderr
    assert load_scene(path) == random_scene(0, 102)


def test_a_wide_bench_scene_is_written_and_a_bad_family_or_compute_refused(tmp_path):
    from spotgrasp.bench.wide import wide_scene
    from spotgrasp.config import load_scene

    path = tmp_path / "wide.yaml"
    result = spotgrasp("bench", "scene", "3", "--seed", "1", "--family", "wide", "--out", str(path))
    assert result.returncode == 0, result.stderr
    assert load_scene(path) == wide_scene(1, 3)
    bad = spotgrasp("bench", "--family", "narrow", "--scenes", "1")
    assert bad.returncode == 2 and "--family" in bad.stderr and "Traceback" not in bad.stderr
    bad = spotgrasp("bench", "--compute", "free", "--scenes", "1")
    assert bad.returncode == 2 and "--compute" in bad.stderr and "Traceback" not in bad.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--executor", "bogus"], "error: --executor: expected one of local, ray, got 'bogus'"),
        (["--address", "head:6379"], "error: --address names a Ray cluster: add --executor ray"),
        (["--executor", "ray", "--address", "127.0.0.1:1"], "no Ray cluster answers at"),
        ([], "pass --resume to continue it"),
    ],
    ids=["unknown-executor", "address-without-ray", "no-cluster-there", "report-exists"],
)
def test_bench_executor_and_resume_misuse_exits_2_with_one_line(tmp_path, args, message):
    (tmp_path / "dynamic_grasp.json").write_text("{}")  # a finished report, not to be lost
    result = spotgrasp("bench", "--scenes", "1", "--out", str(tmp_path), *args)
    assert result.returncode == 2
    assert message in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert (tmp_path / "dynamic_grasp.json").read_text() == "{}"


def test_bench_on_ray_without_ray_installed_exits_2_saying_how_to_install(tmp_path):
    probe = (
        "import sys; sys.modules['ray'] = None; from spotgrasp.cli import app;"
        f"app(['bench', '--scenes', '1', '--executor', 'ray', '--out', {str(tmp_path)!r}])"
    )
    result = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        "error: --executor ray: Ray is not installed (pip install 'spotgrasp[ray]')"
    ]
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize(
    ("args", "message"),
    [(["--strategy", "teleport"], "--strategy"), (["--strategy", "continuous"], "--record")],
)
def test_recording_a_bench_trial_checks_its_options_first(tmp_path, args, message):
    record = tmp_path / ("trial.rrd" if message != "--record" else "trial.txt")
    result = spotgrasp("bench", "scene", "3", *args, "--record", str(record))
    assert result.returncode == 2 and message in result.stderr, result.stderr
    assert "Traceback" not in result.stderr and not record.exists()
