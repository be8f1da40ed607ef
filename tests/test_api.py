"""The Python API, controller export and drive-level energy accounting."""

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest
import yaml

import jaxpallet as jp
from jaxpallet.cli import compose_config, run
from jaxpallet.model.drive import drive_energy
from jaxpallet.model.load import robot_config

ROOT = Path(__file__).resolve().parent.parent
QUICK = {
    "name": "quick",
    "strategy": "none",
    "refine": {"sign_widths": [5.0, 0.25], "abs_widths": [5.0, 0.25], "iterations": 120, "memory": 30},
}


@pytest.fixture(scope="module")
def result(robot, task):
    return jp.optimize(robot, task, M=6, search=QUICK, name="M0=6 quick")


@pytest.mark.slow  # an end-to-end run (a process of its own, or a whole job): make test-slow
def test_optimize_is_what_the_command_line_runs(robot, task, tmp_path, capsys):
    """The optimize job calls jaxpallet.optimize: the same energy to the last bit, and a
    rerun into the folder resumes through optimize (the record read back, not searched)."""
    api = jp.optimize(robot, task, M=6, search=QUICK)
    overrides = [
        "trajectory.M=6", "search=gradient", "search.name=quick", "search.refine.sign_widths=[5.0,0.25]",
        "search.refine.abs_widths=[5.0,0.25]", "search.refine.iterations=120", "search.refine.memory=30",
        f"output_dir={tmp_path}", "figures=false",
    ]  # fmt: skip
    cli = run(compose_config(overrides))
    record = next(r for r in cli if r.name == "M0=6 quick")
    assert record.total == api.total and api.feasible and api.record.search_info.stop is jp.StopReason.REFINED
    again = run(compose_config(overrides))
    assert "M0=6 quick: resumed from" in capsys.readouterr().out
    assert next(r for r in again if r.name == "M0=6 quick").time == record.time  # the record as first written
    assert jp.optimize(robot, task, M=6, search=QUICK, folder=tmp_path).resumed


def test_result_motion_and_coefficients(result, task):
    t = np.linspace(0.0, float(task.duration), 9)
    m = result.motion(t)
    assert m.q.shape == (9, 4) and m.jerk.shape == (9, 4)
    q0, qf = jp.joint_boundary(result.robot, task)
    np.testing.assert_allclose(np.asarray(m.q)[[0, -1]], np.stack([q0, qf]), atol=1e-12)
    np.testing.assert_allclose(np.asarray(m.qd)[[0, -1]], 0.0, atol=1e-12)
    c = result.coefficients  # θ(t) = a0 + Σ a_n cos nω0t + b_n sin nω0t, by hand:
    n = np.arange(1, c.a.shape[1] + 1)
    by_hand = c.a0[:, None] + c.a @ np.cos(np.outer(n, c.omega0 * t)) + c.b @ np.sin(np.outer(n, c.omega0 * t))
    np.testing.assert_allclose(by_hand.T, np.asarray(m.q[:, :3]), atol=1e-10)
    assert c.a.shape == (3, 6) and isinstance(result.limits, jp.Feasibility) and len(result.limits.jerk_vs_345) == 3
    assert result.energy.total.shape == (3,) and result.total == pytest.approx(float(np.sum(result.energy.total)))
    poly = jp.optimize(result.robot, task, law="poly4567")
    assert poly.coefficients.shape == (4, 8) and poly.limits.jerk_vs_345 == pytest.approx([0.875] * 3)


def test_save_and_load_round_trip(result, tmp_path):
    folder = result.save(tmp_path / "saved")
    back = jp.load_result(folder)
    assert back.total == result.total and back.name == result.name and back.plan.M == 6
    assert back.plan.search == result.plan.search and back.plan.limits == result.plan.limits
    assert back.record.energy.sum == result.record.energy.sum and back.record.limits == result.record.limits
    t = np.linspace(0.0, 3.5, 7)
    np.testing.assert_allclose(np.asarray(back.motion(t).q), np.asarray(result.motion(t).q), atol=1e-13)
    with pytest.raises(jp.DataFileError, match=r"no run named 'nope' \(runs: M0=6 quick\)"):
        jp.load_result(folder, "nope")
    with pytest.raises(jp.DataFileError, match=r"not an optimize output folder \(no results.json\)"):
        jp.load_result(tmp_path)


def test_load_result_of_an_earlier_version(result, tmp_path):
    """A folder as jaxpallet 0.1.0 of December 13 wrote it: no limits, drive, boundary jerk
    or robot parameters in its files, and a robot config without limits."""
    folder = result.save(tmp_path / "old")
    doc = json.loads((folder / "results.json").read_text())
    doc.pop("robot_parameters")
    old_robot = robot_config("md1200yj")
    old_robot.pop("limits")
    doc["config"] = {"robot": old_robot}
    (folder / "results.json").write_text(json.dumps(doc))
    path = folder / "runs" / "M0_6_quick.json"
    run_doc = json.loads(path.read_text())
    for key in ("limits", "feasible", "drive", "boundary_jerk", "scale_power"):
        run_doc["record"].pop(key)
    path.write_text(json.dumps(run_doc))
    back = jp.load_result(folder)
    assert back.total == result.total
    assert back.feasible == result.feasible  # checked again on first use
    assert float(back.drive.shared_bus) == pytest.approx(float(result.drive.shared_bus), rel=1e-12)


def _read_csv(path):
    lines = Path(path).read_text().splitlines()
    comments = [line for line in lines if line.startswith("#")]
    rows = list(csv.reader([line for line in lines if not line.startswith("#")]))
    return comments, rows[0], np.array(rows[1:], dtype=float)


def test_csv_export(result, tmp_path):
    path = result.export(tmp_path / "m.csv", dt=0.001)
    comments, header, data = _read_csv(path)
    assert header == [
        "t_s",
        *[f"{k}{j}" for k in ("q", "qd", "qdd", "jerk") for j in range(1, 5)],
        "tau_motor1",
        "tau_motor2",
        "tau_motor3",
        "P1",
        "P2",
        "P3",
        "P_bus",
    ]
    assert (
        any("M = 6" in c for c in comments)
        and any(f"total {result.total:.3f}" in c for c in comments)
        and any(jp.__version__ in c for c in comments)
    )
    col = {name: data[:, i] for i, name in enumerate(header)}
    assert len(data) == 3501 and col["t_s"][0] == 0.0 and col["t_s"][-1] == pytest.approx(3.5, abs=1e-12)
    q0, qf = (np.asarray(x) for x in jp.joint_boundary(result.robot, result.task))
    np.testing.assert_allclose(data[0, 1:5], q0, atol=1e-9)
    np.testing.assert_allclose(data[-1, 1:5], qf, atol=1e-9)
    np.testing.assert_allclose(data[[0, -1], 5:13], 0.0, atol=1e-9)  # at rest: speeds, accelerations
    # Integrating the power columns back gives the run's energies (trapezoid over 1 ms rows).
    energy = [np.trapezoid(col[f"P{j}"], col["t_s"]) for j in (1, 2, 3)]
    np.testing.assert_allclose(energy, result.energy.total, rtol=5e-3)
    assert np.trapezoid(np.maximum(col["P_bus"], 0.0), col["t_s"]) == pytest.approx(float(result.drive.shared_bus), rel=5e-3)
    four = result.export(tmp_path / "m4.csv", dt=0.004)
    assert len(_read_csv(four)[2]) == 876


def test_export_periods_and_retiming(result, tmp_path):
    with pytest.raises(
        jp.ConfigError,
        match=r"task\.duration = 3\.5 s is not a whole number of export\.dt = 0\.0015 s periods .*round_duration=true.*3\.501 s",
    ):
        result.export(tmp_path / "x.csv", dt=0.0015)
    path = result.export(tmp_path / "r.csv", dt=0.0015, round_duration=True)
    comments, _, data = _read_csv(path)
    assert any("RE-TIMED from T = 3.5 s to 3.501 s" in c for c in comments)
    assert data[-1, 0] == pytest.approx(3.501, abs=1e-12) and len(data) == 2335
    np.testing.assert_allclose(data[-1, 1:5], np.asarray(jp.joint_boundary(result.robot, result.task)[1]), atol=1e-9)
    for dt in (0.0, -1e-3, float("nan")):
        with pytest.raises(jp.ConfigError, match=r"^export\.dt = "):
            result.export(tmp_path / "y.csv", dt=dt)
    with pytest.raises(jp.ConfigError, match=r"^export\.format = 'json' must be csv or ros2$"):
        result.export(tmp_path / "z.json", format="json")


def test_ros2_export(result, tmp_path):
    path = result.export(tmp_path / "m.yaml", dt=0.004, format="ros2")
    doc = yaml.safe_load(path.read_text())
    assert doc["joint_names"] == ["waist", "shoulder", "elbow", "wrist"]
    points = doc["points"]
    assert len(points) == 876
    times = [p["time_from_start"]["sec"] + 1e-9 * p["time_from_start"]["nanosec"] for p in points]
    assert np.all(np.diff(times) > 0) and times[-1] == pytest.approx(3.5, abs=1e-12)
    assert points[1]["time_from_start"] == {"sec": 0, "nanosec": 4_000_000}
    for p in points[:3]:
        assert len(p["positions"]) == len(p["velocities"]) == len(p["accelerations"]) == len(p["effort"]) == 4


@pytest.mark.slow  # an end-to-end run (a process of its own, or a whole job): make test-slow
def test_export_job_and_its_bad_input(result, tmp_path):
    folder = result.save(tmp_path / "job")
    out = run(compose_config(["job=export", f"export.results={folder}", "export.format=ros2", "export.dt=0.004"]))
    assert Path(out["path"]) == folder / "export" / "M0_6_quick_4ms.yaml" and Path(out["path"]).exists()
    cases = [
        (["export.run=nope"], f"error: {folder}: no run named 'nope' (runs: M0=6 quick)"),
        (["export.dt=0"], "error: export.dt = 0 s must be > 0"),
        (["export.format=json"], "error: export.format = 'json' must be csv or ros2"),
        (["energy.accounting=grid", "job=optimize"], "error: energy.accounting = 'grid' must be one of paper, shared_bus or regenerative"),
    ]
    for extra, message in cases:
        args = [sys.executable, "-m", "jaxpallet", "job=export", f"export.results={folder}", f"hydra.run.dir={tmp_path / 'h'}", *extra]
        proc = subprocess.run(args, capture_output=True, text=True, timeout=300)
        assert proc.returncode == 2, proc.stderr
        assert proc.stderr.strip().splitlines() == [message]
    with pytest.raises(jp.DataFileError, match="not an optimize output folder"):
        run(compose_config(["job=export", f"export.results={tmp_path}"]))


def test_bus_energy_never_exceeds_the_papers(result, robot, task):
    d = result.drive
    assert d.regenerative <= d.shared_bus <= d.paper + 1e-9
    assert float(d.paper) == pytest.approx(result.total, rel=1e-12)
    base = jp.optimize(robot, task, law="poly345").drive
    # The elbow lowers the arm on this move: its braking feeds the waist on a shared bus.
    assert base.shared_bus < base.paper - 100.0 and float(base.brake) == pytest.approx(0.0, abs=1e-9)


def test_accountings_agree_when_every_joint_motors(robot):
    """A pure waist rotation at a fixed reach: the waist drives all along against its
    friction, the arm holds still (copper loss only), so nothing brakes."""
    task = jp.task_from_config({"start": [1.5, 0.0, 0.6, 0.0], "end": [0.0, 1.5, 0.6, 0.0], "duration": 3.0})
    q0, qf = jp.joint_boundary(robot, task)
    grid = jp.TimeGrid.midpoint(3.0, 1000)
    m = jp.poly345(q0, qf, 3.0, grid.t)
    p = jp.power(robot, m.q[:, :3], m.qd[:, :3], m.qdd[:, :3])
    assert float(jnp.min(p.shaft)) >= 0.0
    d = drive_energy(grid, p, 0.9)
    assert float(d.shared_bus) == pytest.approx(float(d.paper), rel=1e-12)
    assert float(d.regenerative) == pytest.approx(float(d.paper), rel=1e-12) and float(d.brake) == 0.0


@pytest.mark.slow  # a minute or more with an empty compilation cache: make test-slow
def test_the_bus_can_be_the_objective(robot, task):
    paper = jp.optimize(robot, task, M=6, search=QUICK)
    bus = jp.optimize(robot, task, M=6, search=QUICK, energy={"objective": "shared_bus"})
    assert bus.drive.shared_bus < paper.drive.shared_bus - 1.0  # it minimised what it was asked to
    assert bus.drive.shared_bus <= bus.total


@pytest.mark.slow
def test_quickstart_example(tmp_path):
    proc = subprocess.run(
        [sys.executable, str(ROOT / "experiments" / "examples" / "quickstart.py"), str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "feasible: True" in proc.stdout and (tmp_path / "M0_8_best_1ms.csv").exists()
    r = jp.load_result(tmp_path)  # the best preset at M = 8 under the default limits: within 0.1% of the best known
    assert r.record.gap is not None and r.record.gap.gap_pct <= 0.1
    shutil.rmtree(tmp_path)
