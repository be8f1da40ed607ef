"""Gradient refinement with continuation."""

import dataclasses

import jax.numpy as jnp
import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.io.configs import load_preset
from jaxpallet.search import evolution as S
from jaxpallet.search import problem as ev
from jaxpallet.search import refine as R
from jaxpallet.search.method import run_method
from jaxpallet.spec import from_config


@pytest.fixture(scope="module")
def problem8(robot, task):
    return ev.make_problem(robot, task, 8)


@pytest.fixture(scope="module")
def ga_best(problem8, robot, task):
    spec = dataclasses.replace(from_config(S.SearchSpec, load_preset("search", "ga_paper"), "search"), progress_every=0)
    result, _ = S.run_search(spec, problem8, ev.polynomial_start(robot, task, problem8), seed=0)
    return np.asarray(result.best), float(result.best_fitness)


def test_refinement_lowers_a_ga_result_and_reports_the_exact_energy(problem8, ga_best):
    z_ga, e_ga = ga_best
    spec = from_config(R.RefineSpec, load_preset("search", "gradient")["refine"], "search.refine")
    result, timing = R.run_refine(spec, problem8, z_ga)
    assert float(result.stage_energy[0]) == pytest.approx(e_ga, rel=1e-12)
    assert float(result.best_energy) < e_ga - 10.0  # the GA's 911 J falls by tens of joules
    exact = float(ev.total_energy(problem8, jnp.asarray(result.best)))  # no smoothing
    assert float(result.best_energy) == pytest.approx(exact, rel=1e-12)
    smoothed = float(ev.total_energy(problem8, jnp.asarray(result.best), ev.Smoothing(jnp.asarray(20.0), jnp.asarray(20.0))))
    assert abs(smoothed - exact) > 1e-3  # the smoothing is real, and it is not what is reported
    assert np.all(np.diff(result.stage_energy) < 1.0)  # continuation: no stage undoes the last
    assert timing["run_s"] > 0 and int(result.evaluations) > spec.stages


def test_refinement_never_reports_worse_than_its_start(problem8, ga_best):
    z_ga, e_ga = ga_best
    # One tiny stage with a huge smoothing width: the smoothed optimum is poor, so the
    # exact energy after it is worse than the start, and the start is what comes back.
    spec = R.RefineSpec(sign_widths=(500.0,), abs_widths=(2000.0,), iterations=30)
    result, _ = R.run_refine(spec, problem8, z_ga)
    assert float(result.stage_energy[1]) > e_ga
    assert float(result.best_energy) == pytest.approx(e_ga, rel=1e-12)
    np.testing.assert_array_equal(result.best, z_ga)


def test_hybrid_and_gradient_presets_run(problem8, robot, task):
    z0 = ev.polynomial_start(robot, task, problem8)
    e0 = float(ev.total_energy(problem8, z0))
    grad = from_config(S.SearchSpec, load_preset("search", "gradient"), "search")
    z, info = run_method(grad, problem8, z0, seed=0)
    assert float(ev.total_energy(problem8, jnp.asarray(z))) < 0.82 * e0  # 1095 -> < 898 J
    assert info["refine_stage_energy"][0] == pytest.approx(e0, rel=1e-12) and info["evaluations"] > 100
    assert grad.resolved_strategy(problem8.dim) == "optax lbfgs"
    hybrid = from_config(S.SearchSpec, load_preset("search", "hybrid"), "search")
    assert hybrid.resolved_strategy(problem8.dim) == "CMA_ES + optax lbfgs"


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"optimizer": "sgd"}, r"search\.refine\.optimizer = 'sgd' must be lbfgs or adam"),
        ({"sign_widths": [1.0, 0.0], "abs_widths": [1.0, 0.1]}, r"search\.refine\.sign_widths = \[1\.0, 0\.0\] must all be finite and > 0"),
        ({"abs_widths": [1.0]}, r"search\.refine\.abs_widths = \(1\.0,\) needs one width per stage"),
        ({"iterations": 0}, r"search\.refine\.iterations = 0 must be a whole number >= 1"),
    ],
)
def test_bad_refine_settings(change, message):
    with pytest.raises(jp.ConfigError, match=message):
        from_config(R.RefineSpec, {**load_preset("search", "gradient")["refine"], **change}, "search.refine")


def test_gradient_only_needs_a_refinement():
    with pytest.raises(jp.ConfigError, match=r"search\.strategy = 'none' is none, so search\.refine must say how to refine"):
        from_config(S.SearchSpec, {"name": "x", "strategy": "none"}, "search")
