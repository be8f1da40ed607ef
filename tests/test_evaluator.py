"""The jit + vmap population evaluator."""

import jax.numpy as jnp
import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.search.problem import fit_path, motion


def test_batched_equals_one_by_one(problem8):
    pop = jnp.asarray(np.random.default_rng(0).normal(scale=0.05, size=(12, problem8.dim)))
    fitness, valid = jp.population_fitness(problem8, pop)
    one_by_one = np.array([float(jp.total_energy(problem8, z)) for z in pop])
    np.testing.assert_allclose(np.asarray(fitness), one_by_one, rtol=1e-12)
    assert bool(np.all(np.asarray(valid)))


def test_fitness_is_the_sum_of_joint_totals(problem8, motion345, robot):
    z = jnp.asarray(np.random.default_rng(1).normal(scale=0.05, size=problem8.dim))
    e = jp.trajectory_energy(problem8, z)
    m = motion(problem8, z)
    e_api = jp.energy(robot, problem8.grid, m.q, m.qd, m.qdd)  # the public model on the same motion
    np.testing.assert_allclose(np.asarray(e.total), np.asarray(e_api.total), rtol=1e-12)
    assert float(jp.total_energy(problem8, z)) == pytest.approx(float(jnp.sum(e_api.total)), rel=1e-12)


@pytest.mark.parametrize("M", [20, 60])
def test_fourier_fit_of_the_345_path_gives_its_energy(robot, task, motion345, M):
    problem = jp.make_problem(robot, task, M)
    target = jp.poly345(problem.q0, problem.qf, task.duration, problem.grid.t)
    z = fit_path(problem, target)
    grid, m = motion345
    e345 = float(jnp.sum(jp.energy(robot, grid, m.q, m.qd, m.qdd).total))
    assert float(jp.total_energy(problem, z)) == pytest.approx(e345, rel=5e-3)
    # In fact the 3-4-5 path is all but inside the family: within 1e-6.
    assert float(jp.total_energy(problem, z)) == pytest.approx(e345, rel=1e-6)


def test_bad_individuals_get_inf_and_a_flag(problem8):
    pop = jnp.asarray(np.random.default_rng(2).normal(scale=0.05, size=(4, problem8.dim)))
    pop = pop.at[1, 3].set(jnp.nan).at[2, 0].set(jnp.inf)
    fitness, valid = jp.population_fitness(problem8, pop)
    assert np.asarray(valid).tolist() == [True, False, False, True]
    assert np.isinf(np.asarray(fitness)[[1, 2]]).all() and np.isfinite(np.asarray(fitness)[[0, 3]]).all()


def test_no_recompilation_between_populations(problem8, count_compiles):
    rng = np.random.default_rng(3)
    populations = [jnp.asarray(rng.normal(scale=0.05, size=(50, problem8.dim))) for _ in range(4)]
    # Another order in the same bucket: new values, same shapes.
    other = jp.make_problem(problem8.robot, jp.load_task("paper"), 7, bucket=8)
    jp.population_fitness(problem8, populations[0])[0].block_until_ready()
    with count_compiles() as counter:
        for pop in populations[1:]:
            jp.population_fitness(problem8, pop)[0].block_until_ready()
        jp.population_fitness(other, populations[0])[0].block_until_ready()
    assert counter.count == 0
    smaller = jnp.asarray(rng.normal(scale=0.05, size=(10, problem8.dim)))
    with count_compiles() as counter:  # the counter does see a compilation when there is one
        jp.population_fitness(problem8, smaller)[0].block_until_ready()
    assert counter.count == 1
