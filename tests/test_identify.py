"""Friction identification and model validation from (synthetic) measured data."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.cli import compose_config, run
from jaxpallet.fit import identify, validate
from jaxpallet.io.measured import read_columns, write_columns

DATA = Path(__file__).resolve().parent.parent / "experiments" / "data"
sys.path.insert(0, str(DATA))
import make_data  # noqa: E402  (the generator of the shipped data)

TABLES = {  # Tables 2-4: Mfc, Mfs, ωs, σ
    "waist": (0.827, 1.276, 15.271, 0.056),
    "shoulder": (0.565, 3.031, 26.103, 0.057),
    "elbow": (0.015, 0.259, 16.703, 0.0066),
}


def _noiseless(robot, task, joint, tmp_path):
    j = jp.JOINT_NAMES.index(joint)
    speeds = make_data.sampling_plan(80.0 if joint == "waist" else 75.0)
    f = make_data.friction_torque(robot, j, speeds)
    path = tmp_path / f"{joint}.csv"
    if joint == "waist":
        write_columns(path, {"speed_deg_s": speeds, "motor_torque_Nm": f})
    else:
        g = make_data.pose_torque(robot, task, j)
        write_columns(path, {"speed_deg_s": speeds, "torque_forward_Nm": g + f, "torque_reverse_Nm": g - f})
    return path


@pytest.mark.parametrize("joint", jp.JOINT_NAMES)
def test_noiseless_identification_recovers_tables_2_to_4(robot, task, joint, tmp_path):
    m = identify.read_measurement(_noiseless(robot, task, joint, tmp_path))
    assert m.method == ("direct" if joint == "waist" else "reciprocating")
    result = identify.identify(robot, joint, m)
    np.testing.assert_allclose(result.params, TABLES[joint], rtol=1e-4)
    assert result.rms_residual < 1e-8


@pytest.mark.parametrize("joint", jp.JOINT_NAMES)
def test_shipped_noisy_data_within_three_standard_errors(robot, joint):
    result = identify.identify(robot, joint, identify.read_measurement(DATA / f"synthetic_friction_{joint}.csv"))
    truth = np.array(TABLES[joint])
    assert np.all(result.std_errors > 0)
    assert np.all(np.abs(result.params - truth) <= 3.0 * result.std_errors), (result.params, result.std_errors)
    # The fit is informative: no parameter's standard error exceeds half its value.
    assert np.all(result.std_errors < 0.5 * truth)


def test_reciprocating_method_separates_gravity_and_friction_exactly(robot, task):
    j = 1
    speeds = make_data.sampling_plan(75.0)
    friction = make_data.friction_torque(robot, j, speeds)
    gravity = make_data.pose_torque(robot, task, j)  # gravity plus spring at S0, motor side
    f, g = identify.separate_reciprocating(gravity + friction, gravity - friction)
    np.testing.assert_allclose(f, friction, rtol=0, atol=1e-15)
    np.testing.assert_allclose(g, gravity, rtol=0, atol=1e-15)
    assert abs(gravity) > 0.5  # a real pose torque was there to separate (N·m, motor side)


def test_identify_job_writes_an_override_the_model_loads(tmp_path):
    out = tmp_path / "identify"
    doc = run(
        compose_config(
            [
                "experiment=identify",
                "identify.joint=shoulder",
                f"identify.data={DATA / 'synthetic_friction_shoulder.csv'}",
                f"output_dir={out}",
            ]
        )
    )
    assert doc["method"] == "reciprocating" and (out / "friction_fit.png").exists()
    assert json.loads((out / "identify.json").read_text())["parameters"]["static"]["within_3_std_errors"]
    robot = jp.load_robot(overrides_file=out / "identified_friction.yaml")
    assert float(robot.friction.static[1]) == pytest.approx(doc["parameters"]["static"]["value"], rel=1e-12)
    assert float(robot.friction.static[0]) == pytest.approx(1.276)  # the other joints are untouched
    again = jp.robot_from_config(compose_config([f"robot.overrides={out / 'identified_friction.yaml'}"]).robot)
    assert float(again.friction.static[1]) == float(robot.friction.static[1])


def test_validation_on_model_data_is_within_half_a_percent(robot, task):
    data = read_columns(DATA / "synthetic_validation_345.csv", ("time_s", *validate.TORQUE, *validate.POWER), increasing="time_s")
    result = validate.validate(robot, task, validate.trajectory_function(robot, task, "poly345"), data, order=10)
    for row in result["joints"]:
        assert abs(row["error_pct"]) < 0.5, row
    assert abs(result["total"]["error_pct"]) < 0.5
    # The model's own mechanical energy is the Table 11 "simulation" row.
    assert result["joints"][1]["simulation_J"] == pytest.approx(103.07, abs=0.01)


def test_validate_job_prints_table_11(tmp_path, capsys):
    run(compose_config(["experiment=validate", f"validate.data={DATA / 'synthetic_validation_345.csv'}", f"output_dir={tmp_path}"]))
    out = capsys.readouterr().out
    assert "| comparison object | waist joint | shoulder joint | elbow joint | total mechanical energy |" in out
    assert (tmp_path / "fig12_motor_torque.png").exists() and (tmp_path / "fig15_mechanical_power.png").exists()


BAD = {
    "missing column": ("speed_deg_s,torque_forward_Nm\n" + "1,2\n" * 8, r"missing column 'motor_torque_Nm' \(direct method\)"),
    "non-numeric cell": (
        "speed_deg_s,motor_torque_Nm\n0,1\n1,abc\n" + "2,1\n" * 6,
        r"line 3, column 'motor_torque_Nm': 'abc' is not a number",
    ),
    "too few points": ("speed_deg_s,motor_torque_Nm\n0,1\n1,2\n", r"2 data rows, need at least 6"),
    "negative speed": ("speed_deg_s,motor_torque_Nm\n" + "1,1\n" * 5 + "-2,1\n", r"line 7, column 'speed_deg_s': '-2' must be >= 0"),
}


@pytest.mark.parametrize("case", BAD)
def test_malformed_friction_csv(tmp_path, case):
    text, message = BAD[case]
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(jp.DataFileError, match=rf"^{path}: {message}"):
        identify.read_measurement(path)


def test_unsorted_time_is_named(tmp_path):
    path = tmp_path / "unsorted.csv"
    cols = ["time_s", *validate.TORQUE, *validate.POWER]
    rows = [[0.0] + [1.0] * 6, [0.1] + [1.0] * 6, [0.05] + [1.0] * 6]
    path.write_text(",".join(cols) + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    with pytest.raises(jp.DataFileError, match=rf"^{path}: line 4, column 'time_s': 0\.05 does not increase on the row before \(0\.1\)"):
        read_columns(path, cols, increasing="time_s")


def test_malformed_csv_on_the_command_line_exits_with_one_line(tmp_path, cli):
    path = tmp_path / "bad.csv"
    path.write_text("time_s,torque_waist_Nm\n0,1\n")
    assert cli("experiment=validate", f"validate.data={path}", f"output_dir={tmp_path}") == (
        2,
        [f"error: {path}: line 1: missing column 'torque_shoulder_Nm' (found: time_s, torque_waist_Nm)"],
    )


@pytest.mark.slow  # a whole job, a peer solver or a browser: make test-slow
def test_validate_a_fourier_run_from_an_optimize_folder(robot, task, tmp_path):
    """validate.trajectory = {results, run}: the motion of a searched Fourier run."""
    run(compose_config(["experiment=smoke", f"output_dir={tmp_path}", "figures=false"]))
    spec = {"results": str(tmp_path), "run": "M0=5 smoke"}
    motion = validate.trajectory_function(robot, task, spec)
    t = np.linspace(0.0, float(task.duration), 351)
    tau, power = validate.model_signals(robot, motion(t), 0.0)
    cols = {"time_s": t} | {c: tau[:, j] for j, c in enumerate(validate.TORQUE)} | {c: power[:, j] for j, c in enumerate(validate.POWER)}
    data_path = tmp_path / "fourier_run.csv"
    write_columns(data_path, cols)
    override = f"validate.trajectory={{results:'{tmp_path}',run:'M0=5 smoke'}}"  # Hydra's dict syntax
    doc = run(compose_config(["experiment=validate", f"validate.data={data_path}", override, f"output_dir={tmp_path / 'v'}"]))
    assert abs(doc["total"]["error_pct"]) < 0.5
    results = json.loads((tmp_path / "results.json").read_text())
    mech = {r["name"]: r["energy"]["sum"]["mechanical"] for r in results["trajectories"]}
    assert doc["total"]["simulation_J"] == pytest.approx(mech["M0=5 smoke"], rel=1e-3)  # 1000 vs 200 samples
    with pytest.raises(jp.DataFileError, match=r"no run named 'nope'"):
        validate.trajectory_function(robot, task, {"results": str(tmp_path), "run": "nope"})
