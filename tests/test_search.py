"""The compiled evosax search."""

import dataclasses

import jax.numpy as jnp
import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.io.configs import load_preset
from jaxpallet.search import evolution as S
from jaxpallet.search import problem as ev
from jaxpallet.spec import from_config


@pytest.fixture(scope="module")
def problem8(robot, task):
    return ev.make_problem(robot, task, 8)


@pytest.fixture(scope="module")
def start(problem8, task):
    return ev.fit_path(problem8, jp.poly345(problem8.q0, problem8.qf, task.duration, problem8.grid.t))


@pytest.fixture(scope="module")
def ga_paper():
    return dataclasses.replace(from_config(S.SearchSpec, load_preset("search", "ga_paper"), "search"), progress_every=0)


@pytest.fixture(scope="module")
def ga_run(ga_paper, problem8, start):
    return S.run_search(ga_paper, problem8, start, seed=0)


def test_ga_paper_lowers_the_best_energy(ga_run, problem8, start):
    result, _ = ga_run
    h = result.history[np.isfinite(result.history)]
    assert len(h) == 201 and int(result.generations) == 200 and int(result.evaluations) == 50 * 201
    assert np.all(np.diff(h) <= 0.0)  # the archived best never rises
    e0 = float(ev.total_energy(problem8, start))  # the 3-4-5 path, 1095 J
    assert h[0] <= e0
    assert float(result.best_fitness) < 0.9 * e0  # > 10% saved (the paper: 13.1%)
    assert float(ev.total_energy(problem8, jnp.asarray(result.best))) == pytest.approx(float(result.best_fitness), rel=1e-12)


def test_same_seed_same_result_and_no_recompile(ga_run, ga_paper, problem8, start, count_compiles):
    first, _ = ga_run
    with count_compiles() as counter:
        again, timing = S.run_search(ga_paper, problem8, start, seed=0)
    assert counter.count == 0 and timing["compile_s"] < 0.05
    np.testing.assert_array_equal(again.best, first.best)
    np.testing.assert_array_equal(again.history, first.history)
    other, _ = S.run_search(ga_paper, problem8, start, seed=1)
    assert float(other.best_fitness) != float(first.best_fitness)


def test_stall_and_fitness_limit_stop(ga_paper, problem8, start):
    stall = dataclasses.replace(ga_paper, stall_generations=5, function_tolerance=0.5)
    result, _ = S.run_search(stall, problem8, start, seed=0)
    assert S.STOP_REASONS[int(result.stop)] == "stall" and int(result.generations) == 5
    limit = dataclasses.replace(ga_paper, fitness_limit=5000.0)
    result, _ = S.run_search(limit, problem8, start, seed=0)
    assert S.STOP_REASONS[int(result.stop)] == "fitness_limit" and int(result.generations) == 0


def test_cma_beats_the_paper_ga(problem8, start, ga_run):
    spec = S.SearchSpec(
        name="cma",
        strategy="auto_cma",
        population_size=16,
        max_generations=400,
        stall_generations=100,
        init_std=0.05,
        progress_every=0,
    )
    result, _ = S.run_search(spec, problem8, start, seed=0)
    assert float(result.best_fitness) < float(ga_run[0].best_fitness)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"population_size": 1}, r"search\.population_size = 1 must be a whole number >= 2"),
        ({"strategy": "PSO"}, r"search\.strategy = 'PSO' must be one of"),
        ({"crossover_rate": 1.5}, r"search\.crossover_rate = 1\.5 must be in \[0, 1\]"),
        ({"popsize": 10}, r"search\.popsize is not a search setting"),
    ],
)
def test_bad_search_settings(change, message):
    with pytest.raises(jp.ConfigError, match=message):
        from_config(S.SearchSpec, {**load_preset("search", "ga_paper"), **change}, "search")
