"""The compiled evosax search."""

import dataclasses

import jax.numpy as jnp
import numpy as np
import pytest

import jaxpallet as jp


@pytest.fixture(scope="module")
def ga_paper():
    return dataclasses.replace(jp.load_search("ga_paper"), progress_every=0)


@pytest.fixture(scope="module")
def ga_run(ga_paper, problem8, start):
    """The paper's GA (Table 13: population 50, 200 generations), the one full GA run here."""
    return jp.run_search(ga_paper, problem8, start, seed=0)


def test_ga_paper_lowers_the_best_energy(ga_run, problem8, start):
    result, _ = ga_run
    h = result.history[np.isfinite(result.history)]
    assert len(h) == 201 and int(result.generations) == 200 and int(result.evaluations) == 50 * 201
    assert np.all(np.diff(h) <= 0.0)  # the archived best never rises
    e0 = float(jp.total_energy(problem8, start))  # the 3-4-5 path, 1095 J
    assert h[0] <= e0
    assert float(result.best_fitness) < 0.9 * e0  # > 10% saved (the paper: 13.1%)
    assert float(jp.total_energy(problem8, jnp.asarray(result.best))) == pytest.approx(float(result.best_fitness), rel=1e-12)
    assert result.stop_reason is jp.StopReason.MAX_GENERATIONS


def test_same_seed_same_result_and_no_recompile(ga_run, ga_paper, problem8, start, count_compiles):
    first, _ = ga_run
    with count_compiles() as counter:
        again, _ = jp.run_search(ga_paper, problem8, start, seed=0)
    assert counter.count == 0
    np.testing.assert_array_equal(again.best, first.best)
    np.testing.assert_array_equal(again.history, first.history)
    other, _ = jp.run_search(ga_paper, problem8, start, seed=1)
    assert float(other.best_fitness) != float(first.best_fitness)


def test_stall_and_fitness_limit_stop(ga_paper, problem8, start):
    small = dataclasses.replace(ga_paper, population_size=8, max_generations=20)
    stall = dataclasses.replace(small, stall_generations=5, function_tolerance=0.5)
    result, _ = jp.run_search(stall, problem8, start, seed=0)
    assert result.stop_reason is jp.StopReason.STALL and int(result.generations) == 5
    limit = dataclasses.replace(small, fitness_limit=5000.0)
    result, _ = jp.run_search(limit, problem8, start, seed=0)
    assert result.stop_reason is jp.StopReason.FITNESS_LIMIT and int(result.generations) == 0


def test_cma_beats_the_paper_ga(problem8, start, ga_run):
    spec = jp.SearchSpec(
        name="cma",
        strategy="auto_cma",
        population_size=16,
        max_generations=400,
        stall_generations=100,
        init_std=0.05,
        progress_every=0,
    )
    result, _ = jp.run_search(spec, problem8, start, seed=0)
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
        jp.search_spec({"preset": "ga_paper", **change})
