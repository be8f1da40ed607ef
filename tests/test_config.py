"""Bad robot and task values give one clear error naming the parameter."""

import math
import subprocess
import sys

import pytest

import jaxpallet as jp
from jaxpallet.model.load import robot_config


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("bodies.big_arm_mass", -1.0, r"robot\.bodies\.big_arm_mass = -1\.0 kg must be > 0"),
        ("geometry.forearm_length", -0.5, r"robot\.geometry\.forearm_length = -0\.5 m must be > 0"),
        ("geometry.big_arm_length", 0.0, r"robot\.geometry\.big_arm_length = 0\.0 m must be > 0"),
        ("spring.preload", math.nan, r"robot\.spring\.preload = nan N is not a finite number"),
        ("friction.viscous", [0.05, -0.01, 0.0], r"robot\.friction\.viscous = \[0\.05, -0\.01, 0\.0\] N m s/rad must be >= 0"),
        ("drive.winding_resistance", "abc", r"robot\.drive\.winding_resistance = 'abc' is not a number"),
        ("drive.waist_stage_signs", [1.0, -1.0], r"robot\.drive\.waist_stage_signs = \[1\.0, -1\.0\] needs 3 entries"),
        ("drive.gear_ratio", [139.1, 171.0], r"robot\.drive: per-joint values need 3 entries"),
    ],
)
def test_bad_robot_values(name, value, message):
    with pytest.raises(jp.ConfigError, match=message):
        jp.load_robot(overrides={name: value})


def test_missing_calibration_says_what_to_run(tmp_path):
    cfg = robot_config("md1200yj")
    cfg["calibration"] = str(tmp_path / "none.yaml")
    with pytest.raises(jp.ConfigError, match=r"robot\.bodies\.turret_izz has no value.*jaxpallet experiment=calibrate"):
        jp.robot_from_config(cfg)


def test_unknown_robot():
    with pytest.raises(jp.ConfigError, match=r"robot 'nope' is not in .*known: md1200yj"):
        jp.load_robot("nope")


BASE_TASK = {"start": [1.2, 1.8, 0.8, 0.0], "end": [-1.2, 1.2, 0.5, 0.0], "duration": 3.5}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"duration": 0.0}, r"task\.duration = 0\.0 s must be > 0"),
        ({"duration": -3.5}, r"task\.duration = -3\.5 s must be > 0"),
        ({"duration": math.nan}, r"task\.duration = nan s is not a finite number"),
        ({"start": [1.2, math.nan, 0.8, 0.0]}, r"task\.start = \[1\.2, nan, 0\.8, 0\.0\] is not a finite number"),
        ({"end": [1.2, 1.8, 0.8]}, r"task\.end = \[1\.2, 1\.8, 0\.8\] must be a pose \(X, Y, Z, Φ\) of 4 numbers"),
        ({"payload": 150.0}, r"task\.payload = 150\.0 kg must be in \[0, 120\.0\]"),
        ({"duration": None}, r"task\.duration is missing"),
    ],
)
def test_bad_task_values(change, message):
    with pytest.raises(jp.ConfigError, match=message):
        jp.task_from_config({**BASE_TASK, **change})


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "jaxpallet", *args], capture_output=True, text=True, timeout=300)


def test_cli_bad_value_exits_with_one_line():
    proc = _cli("task.duration=-1", "hydra.run.dir=/tmp/jaxpallet-test-cli")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert lines == ["error: task.duration = -1.0 s must be > 0"]


def test_cli_unreachable_pose_exits_with_one_line(cli, tmp_path):
    status, [line] = cli("task.end=[3.0,1.0,0.8,0.0]", f"output_dir={tmp_path}")
    assert status == 2
    assert line.startswith("error: pose (X, Y, Z, Φ) = (3, 1, 0.8, 0) is unreachable")
