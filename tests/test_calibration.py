"""The calibration against the paper's 3-4-5 figures."""

import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.cli import compose_config
from jaxpallet.fit import calibrate as cal
from jaxpallet.io.files import atomic_write
from jaxpallet.jobs import calibrate as calibrate_job
from jaxpallet.model.load import robot_config

PAPER = {  # Table 11 mechanical; Table 16 total and dissipation (J)
    "mechanical": [837.0672, 103.0638, 104.6278],
    "total": [841.11, 109.50, 105.34],
    "dissipation": [799.20, 77.210, 17.925],
}


def test_calibrated_robot_matches_shoulder_and_elbow(robot, motion345):
    """The committed calibration: shoulder and elbow within 1% on all three figures."""
    grid, m = motion345
    e = jp.energy(robot, grid, m.q, m.qd, m.qdd)
    for quantity, paper in PAPER.items():
        model = np.asarray(getattr(e, quantity))
        np.testing.assert_allclose(model[1:], paper[1:], rtol=1e-2, err_msg=quantity)
    # The waist cannot match: its friction alone exceeds the paper's dissipation.
    assert float(e.friction[0]) > PAPER["dissipation"][0]


@pytest.fixture(scope="module")
def fit():
    cfg = compose_config(["experiment=calibrate", "calibrate.write=false"])
    return calibrate_job.run(cfg)


def test_calibration_reproduces_the_committed_values(fit, capsys):
    stored = jp.load_robot("md1200yj")
    for name, value in fit["values"].items():
        assert value == pytest.approx(float(stored.get(name)), rel=1e-6), name
    # Near the independent fit of docs/reference/model.md §6: F0 ≈ 3.2 kN, m_cw ≈ 55 kg, R ≈ 0.49 Ω.
    assert fit["values"]["spring.preload"] == pytest.approx(3200.0, rel=0.05)
    assert fit["values"]["bodies.balancing_weight"] == pytest.approx(55.0, rel=0.05)
    assert fit["values"]["drive.winding_resistance"] == pytest.approx(0.49, rel=0.05)
    assert fit["converged"]


def test_calibration_prints_every_residual(fit, capsys):
    rows = {(r["joint"], r["quantity"]): r for r in fit["rows"]}
    assert len(rows) == 9
    for joint in ("shoulder", "elbow"):
        for quantity in PAPER:
            assert abs(rows[joint, quantity]["error_pct"]) < 1.0
    # The waist's residual is reported, not hidden: +12.8% on dissipation.
    assert rows["waist", "dissipation"]["error_pct"] == pytest.approx(12.76, abs=0.1)


def test_calibration_file_round_trips(tmp_path, fit):
    """The calibration document is what robot_from_config reads back."""
    cfg = robot_config("md1200yj")
    result = cal.CalibrationResult(
        values={k: v * 1.01 for k, v in fit["values"].items()},
        energy=None,
        targets=[],
        unknowns=[cal.Unknown(k, v, 0.0, 1e4) for k, v in fit["values"].items()],
        cost=0.0,
        iterations=0,
        converged=True,
    )
    path = tmp_path / "cal.yaml"
    atomic_write(path, cal.calibration_document(result, "md1200yj", jp.load_task("paper"), 1000))
    cfg["calibration"] = str(path)
    robot = jp.robot_from_config(cfg)
    for name, value in result.values.items():
        assert float(robot.get(name)) == pytest.approx(value, rel=1e-12)
