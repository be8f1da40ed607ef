"""The robot's limits: the dense feasibility check, the constrained search, zero boundary
jerk, the 4-5-6-7 law, and bad limit values."""

import dataclasses

import jax.numpy as jnp
import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.cli import compose_config, run
from jaxpallet.model import limits
from jaxpallet.motion import fourier, synthesis
from jaxpallet.motion.polynomial import PEAK_JERK_345, PEAK_JERK_4567, poly4567, poly4567_coefficients
from jaxpallet.plan.execute import execute_fourier, within_limits

T = 3.5
JERK_ONLY = jp.LimitsSpec(speed=False, torque=False, rms=False)
NONE = jp.limits_spec("none")


def _dense_345(robot, task, spec, scale=1.0):
    q0, qf = jp.joint_boundary(robot, task)
    qf = q0 + scale * (qf - q0)
    t = jnp.asarray(limits.dense_times(T, 1000, spec))
    return limits.check(robot, spec, q0, qf, T, t, jp.poly345(q0, qf, T, t))


def test_dense_check_finds_a_planted_violation(robot, task, boundary):
    """A jerk bound 1% under the 3-4-5 law's peak (which it reaches at both ends, between
    the report grid's midpoints): the check finds the whole 1%, and passes the same motion
    scaled 2% smaller."""
    q0, qf = boundary
    peak = PEAK_JERK_345 * np.abs(np.asarray(qf - q0))[:3] / T**3
    planted = robot.with_params({"limits.jerk": peak / 1.01})
    rec = _dense_345(planted, task, JERK_ONLY)
    assert not rec.feasible and rec.worst.limit == "jerk"
    np.testing.assert_allclose(rec.limits["jerk"].ratio, 1.01, rtol=1e-9)
    grid = jp.TimeGrid.midpoint(T, 1000)
    coarse = np.max(np.abs(np.asarray(jp.poly345(q0, qf, T, grid.t).jerk[:, :3])), axis=0) * 1.01 / peak
    assert np.all(coarse < 1.0075)  # what the report grid alone would have seen
    assert _dense_345(planted, task, JERK_ONLY, scale=0.98).feasible
    # The same for a torque: the reducer's allowable torque 1% under the motion's peak.
    peak_tau = np.asarray(_dense_345(robot, task, JERK_ONLY).limits["reducer_torque"].peak)
    rec = _dense_345(robot.with_params({"limits.reducer_peak_torque": peak_tau / 1.01}), task, JERK_ONLY)
    assert not rec.feasible and rec.reducer_ratio == pytest.approx(1.01, rel=1e-9)


def test_every_result_reports_its_limits(robot, task):
    rec = _dense_345(robot, task, jp.LimitsSpec())
    assert rec.feasible and rec.grid == 8001
    assert tuple(rec.limits) == ("speed", "motor_torque", "rms_torque", "reducer_torque", "jerk", "joint_range")
    assert rec.jerk_vs_345 == pytest.approx([1.0, 1.0, 1.0], rel=1e-9)
    # The joints' ranges: the 3-4-5 law moves monotonically, so its extremes are the task's ends.
    ranges = rec.limits["joint_range"]
    assert ranges.labels == ("θ1", "θ2", "θ3", "θ3 − θ2", "θ4") and ranges.unit == "rad" and max(ranges.ratio) < 1.0
    assert ranges.peak[1] == pytest.approx(1.02512113, abs=1e-6)  # θ2 nearest an end (15°): at S0 (docs/reference/model.md §1)
    assert ranges.bound[1] == pytest.approx(np.radians(15.0)) and ranges.ratio[1] == pytest.approx(
        1 - (1.02512113 - np.radians(15.0)) / np.radians(62.5)
    )
    # The 3-4-5 law of the paper's task: far inside every rating (docs/reference/model.md §9).
    assert rec.limits["reducer_torque"].peak[1] == pytest.approx(858.0, rel=2e-3)  # N·m, shoulder
    assert rec.limits["speed"].bound == pytest.approx([209.44] * 3)
    assert rec.limits["jerk"].bound == (None, None, None)  # no jerk bound: null, ratio 0


QUICK = jp.RefineSpec(sign_widths=(1.0, 0.1), abs_widths=(1.0, 0.1), iterations=300, memory=40, al_rounds=3)


@pytest.fixture(scope="module")
def unconstrained(robot, task):
    """A short unconstrained refinement at M = 8: its energy, the peaks of its answer and
    those of its start (the 3-4-5 path)."""
    problem = jp.make_problem(robot, task, 8, limits=NONE)
    z0 = jp.polynomial_start(robot, task, problem)
    result, _ = jp.run_refine(QUICK, problem, z0)
    peaks = lambda z: {k: np.asarray(v.peak) for k, v in jp.feasibility(problem, z, NONE).limits.items()}
    return float(result.best_energy), peaks(result.best), peaks(z0)


RATING = {
    "speed": "limits.motor_max_speed",
    "motor_torque": "limits.motor_peak_torque",
    "rms_torque": "limits.motor_rated_torque",
    "reducer_torque": "limits.reducer_peak_torque",
    "jerk": "limits.jerk",
}


@pytest.mark.parametrize("limit", ["speed", "motor_torque", "rms_torque", "reducer_torque", "jerk"])
def test_each_limit_can_bind(robot, task, unconstrained, limit):
    """A bound at 85% of the unconstrained answer's peak (where that is above the start's):
    the constrained answer (the refinement, checked on the dense grid and tightened where a
    bound breaks between its samples, as every run is) meets it within the tolerance and
    costs more energy."""
    e_free, peaks, start = unconstrained
    bound = np.maximum(0.85 * peaks[limit], 1.02 * start[limit])
    assert np.any(bound < peaks[limit])  # the unconstrained answer breaks it
    tight = robot.with_params({RATING[limit]: bound})
    spec = dataclasses.replace(NONE, speed=limit == "speed", torque=limit in ("motor_torque", "reducer_torque"), rms=limit == "rms_torque")
    assert limit in jp.make_problem(tight, task, 8, limits=spec).limits
    plan = jp.run_plan(name=limit, M=8, search=jp.SearchSpec(name="quick", strategy="none", refine=QUICK), limits=spec)
    record, _ = execute_fourier(plan, tight, task)
    ratio = max(record.limits.limits[limit].ratio)
    assert record.limits.feasible and ratio <= 1.0 + spec.tolerance, record.limits.worst
    assert ratio > 0.75  # close to the bound (within 25%: it binds on the way; the short schedule may end inside) ...
    assert float(np.sum(record.energy.total)) > e_free + 0.1  # ... and it changed the optimum


@pytest.mark.slow  # a whole job or a compile-heavy run of its own: make test-slow
def test_zero_boundary_jerk(robot, task, boundary):
    q0, qf = (x[:3] for x in boundary)
    fam = fourier.make_family(12, T, bucket=16, zero_jerk=True)
    assert fam.dim_per_joint == fourier.n_free(16, zero_jerk=True) == 2 * 16 - 7
    z = jnp.asarray(np.random.default_rng(0).normal(scale=0.3, size=(3, fam.dim_per_joint)))
    q, qd, qdd, jerk = synthesis.evaluate_at(fam, fourier.coefficients(fam, z, q0, qf), jnp.array([0.0, T]))
    np.testing.assert_allclose(np.asarray(q), np.stack([q0, qf]), atol=1e-9, rtol=0)
    for x in (qd, qdd, jerk):
        np.testing.assert_allclose(np.asarray(x), 0.0, atol=1e-9)
    # The search honours it, the wrist follows 4-5-6-7, and the check sees zero jerk at the ends.
    spec = jp.LimitsSpec(boundary_jerk="zero")
    plan = jp.run_plan(name="zj", M=8, samples=300, search=jp.SearchSpec(name="g", strategy="none", refine=QUICK), limits=spec)
    record, z = execute_fourier(plan, robot, task)
    assert record.boundary_error < 1e-9 and record.boundary_jerk == "zero"
    problem = jp.make_problem(robot, task, 8, limits=spec)
    ends = synthesis.evaluate_at(
        problem.family,
        fourier.coefficients(problem.family, jnp.asarray(z).reshape(3, -1), problem.q0[:3], problem.qf[:3]),
        jnp.array([0.0, T]),
    )
    np.testing.assert_allclose(np.asarray(ends[3]), 0.0, atol=1e-9)
    assert problem.wrist == "poly4567"


def test_poly4567(boundary):
    q0, qf = boundary
    c = np.asarray(poly4567_coefficients(q0, qf, T))
    t = np.linspace(0.0, T, 11)
    m = poly4567(q0, qf, T, t)
    for j in range(4):
        p = np.polynomial.Polynomial(c[j])
        for k, x in enumerate((m.q, m.qd, m.qdd, m.jerk)):
            np.testing.assert_allclose(np.asarray(x[:, j]), p.deriv(k)(t), atol=1e-12)
    ends = poly4567(q0, qf, T, np.array([0.0, T]))
    np.testing.assert_allclose(np.asarray(ends.q), np.stack([q0, qf]), atol=1e-15)
    for x in (ends.qd, ends.qdd, ends.jerk):
        np.testing.assert_allclose(np.asarray(x), 0.0, atol=1e-12)
    mid = poly4567(q0, qf, T, np.array([T / 2]))
    np.testing.assert_allclose(np.abs(np.asarray(mid.jerk[0])), PEAK_JERK_4567 * np.abs(np.asarray(qf - q0)) / T**3, rtol=1e-12)


def test_an_infeasible_answer_is_never_reported_over_a_feasible_start(robot, task):
    """A search whose answer breaks a bound, with a start within it: the start is reported."""
    spec = jp.LimitsSpec(speed=False, torque=False, rms=False, jerk_vs_345=2.0)
    problem = jp.make_problem(robot, task, 8, limits=spec)
    z0 = jp.polynomial_start(robot, task, problem)
    wild = np.asarray(z0) + 0.3  # far outside the jerk bound
    plan = jp.run_plan(name="ga", M=8, samples=1000, search=jp.SearchSpec(name="ga", strategy="SimpleGA"), limits=spec)
    searched = jp.Searched(wild, jp.SearchInfo(stop=jp.StopReason.MAX_GENERATIONS), jp.Timing())
    reported, measured = within_limits(problem, z0, searched, plan)
    np.testing.assert_array_equal(reported.z, np.asarray(z0))
    assert measured.feasible and measured.checked.total == pytest.approx(float(jp.total_energy(problem, z0)), rel=1e-12)
    assert measured.fallback is jp.Fallback.START and measured.source == "start"
    assert jp.feasibility(problem, reported.z, spec).feasible and reported.info.fallback is jp.Fallback.START
    assert "the start, within the limits, is reported" in reported.info.stop_text(jp.feasibility(problem, wild, spec))


@pytest.mark.parametrize(
    ("override", "message"),
    [
        (
            "robot.limits.motor_max_speed.value=[-1,209.44,209.44]",
            r"^robot\.limits\.motor_max_speed = \[-1\.0, 209\.44, 209\.44\] rad/s must be > 0$",
        ),
        (
            "robot.limits.reducer_peak_torque.value=[7840,3920]",
            r"^robot\.limits\.reducer_peak_torque = \[7840\.0, 3920\.0\] N m must be 3 numbers",
        ),
        (
            "robot.limits.motor_peak_torque.value=[87.5,nan,87.5]",
            r"^robot\.limits\.motor_peak_torque = \[87\.5, nan, 87\.5\] N m is not a finite number$",
        ),
        ("limits.jerk=[1,2]", r"^limits\.jerk = \(1\.0, 2\.0\) must be one number or 3 \(waist, shoulder, elbow\)$"),
        ("limits.jerk_vs_345=-2", r"^limits\.jerk_vs_345 = -2 must be > 0$"),
        ("limits.boundary_jerk=smooth", r"^limits\.boundary_jerk = 'smooth' must be free or zero$"),
        ("+limits.acceleration=5", r"^limits\.acceleration is not a limits setting"),
    ],
)
def test_bad_limit_values_are_named(tmp_path, override, message):
    with pytest.raises(jp.ConfigError, match=message):
        run(compose_config([override, "trajectory=poly345", f"output_dir={tmp_path}", "figures=false"]))


def test_bad_limit_on_the_command_line(tmp_path, cli):
    assert cli("limits.jerk_vs_345=nan", f"output_dir={tmp_path}") == (2, ["error: limits.jerk_vs_345 = nan is not a finite number"])


@pytest.mark.slow  # a minute or more with an empty compilation cache: make test-slow
def test_tiny_jerk_front(tmp_path):
    """The jerk front's machinery on a small problem: one row per bound, the files, resume."""
    overrides = [
        "experiment=jerk_front",
        "jerk_front.M=5",
        "jerk_front.samples=200",
        "jerk_front.bounds=[2,null]",
        "jerk_front.bounded.refine.iterations=120",
        "jerk_front.bounded.refine.al_rounds=3",
        "search.refine.iterations=60",
        f"output_dir={tmp_path}",
    ]
    out = run(compose_config(overrides))
    rows = {r["point"]: r for r in out["rows"]}
    assert set(rows) == {"r=2", "unbounded"} and rows["r=2"]["feasible"]
    assert max(rows["r=2"]["jerk_vs_345"]) <= 2.0 * (1 + 1e-3)
    assert rows["unbounded"]["total_J"] <= rows["r=2"]["total_J"] + 1e-9  # warm-started from r = 2: never worse
    assert out["baselines"]["4-5-6-7"]["jerk_ratio"] == pytest.approx(0.875)
    for name in ("front.json", "front.csv", "jerk_front.png"):
        assert (tmp_path / name).exists()
    again = run(compose_config(overrides))  # resumes: the same rows, nothing recomputed
    assert [r["total_J"] for r in again["rows"]] == [r["total_J"] for r in out["rows"]]
