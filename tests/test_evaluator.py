"""The jit + vmap population evaluator."""

import dataclasses

import jax.numpy as jnp
import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.model.limits import DEFAULT, NONE
from jaxpallet.reference import numpy_model
from jaxpallet.search.cost import evaluator_cost
from jaxpallet.search.layout import make_layout
from jaxpallet.search.objective import INFEASIBLE, RANGE_PENALTY, constraint_values
from jaxpallet.search.problem import motion
from jaxpallet.search.starts import fit_path

FLOAT64 = make_layout(precision="float64")
"""A population's fitness in float64 (the default layout's is float32)."""


def test_batched_equals_one_by_one(problem8):
    pop = jnp.asarray(np.random.default_rng(0).normal(scale=0.05, size=(12, problem8.dim)))
    fitness, valid = jp.population_fitness(problem8, pop, FLOAT64)
    one_by_one = np.array([float(jp.total_energy(problem8, z)) for z in pop])
    np.testing.assert_allclose(np.asarray(fitness), one_by_one, rtol=1e-12)
    assert bool(np.all(np.asarray(valid))) and np.asarray(fitness).dtype == np.float64
    default, _ = jp.population_fitness(problem8, pop)  # float32 arithmetic, float64 values
    assert np.asarray(default).dtype == np.float64 and jp.PopulationLayout().precision == "float32"
    np.testing.assert_allclose(np.asarray(default), one_by_one, rtol=2e-6)


@pytest.mark.parametrize("M", [8, 600])
@pytest.mark.parametrize("limited", [False, True])
def test_float32_fitness_ranks_as_float64(robot, task, M, limited):
    """The searches' float32 fitness against float64: within 2e-5 relative (2e-6 at M = 8),
    the same order but among individuals within 2e-5 of each other, the same verdict on
    the limits; with a payload, near the start and far from it."""
    loaded = dataclasses.replace(task, payload=jnp.asarray(120.0))
    problem = jp.make_problem(robot, loaded, M, limits=DEFAULT if limited else NONE)
    start = np.asarray(jp.polynomial_start(robot, loaded, problem))
    rng = np.random.default_rng(M)
    pop = np.concatenate(
        [
            start[None],
            start + rng.normal(scale=0.01, size=(30, problem.dim)) / np.sqrt(M),
            start + rng.normal(scale=0.3, size=(3, problem.dim)),
        ]
    )
    f64 = np.asarray(jp.population_fitness(problem, jnp.asarray(pop), FLOAT64)[0])
    f32 = np.asarray(jp.population_fitness(problem, jnp.asarray(pop))[0])
    np.testing.assert_allclose(f32, f64, rtol=2e-5 if M == 600 else 2e-6)
    i, j = np.triu_indices(len(pop), 1)
    apart = np.abs(f64[i] / f64[j] - 1) > 2e-5
    assert apart.sum() > 100 and np.all(np.sign(f32[i] - f32[j])[apart] == np.sign(f64[i] - f64[j])[apart])
    assert np.array_equal(f32 >= INFEASIBLE, f64 >= INFEASIBLE)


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


# ----------------------------------------------------------------------------- against the NumPy model


@pytest.mark.parametrize("M", [8, 600])
@pytest.mark.parametrize("payload", [0.0, 120.0])
@pytest.mark.parametrize("limited", [False, True])
def test_population_fitness_equals_the_numpy_model(robot, task, M, payload, limited):
    """The compiled population fitness (the searches' evaluator, in float64) against the
    independent NumPy model (Kane's method), to 1e-12: the energy of every individual; under the default
    limits the energy of those within them, and INFEASIBLE x (1 + violation) of the others,
    the violation equal to the worst of the limits' rows as the refinement sees them."""
    loaded = dataclasses.replace(task, payload=jnp.asarray(payload))
    problem = jp.make_problem(robot, loaded, M, limits=DEFAULT if limited else NONE)
    reference = numpy_model.FourierFitness(robot, problem.family, problem.q0, problem.qf, problem.grid.size, payload=payload)
    rng = np.random.default_rng(M + int(payload))
    small = rng.normal(scale=0.02, size=(2, problem.dim)) / np.sqrt(M)
    pop = np.concatenate([np.zeros((1, problem.dim)), small, 3000.0 * small[:1]])  # the last one far past the limits
    fitness, valid = (np.asarray(x) for x in jp.population_fitness(problem, jnp.asarray(pop), FLOAT64))
    assert valid.all()
    energies = np.array([reference(z) for z in pop])
    if not limited:  # the energy, and past the joints' ranges times 1 + their penalty
        np.testing.assert_allclose(fitness, energies * (1.0 + np.array([range_penalty(robot, reference, z) for z in pop])), rtol=1e-12)
        assert fitness[0] == pytest.approx(energies[0], rel=1e-12) and fitness[-1] > 2 * energies[-1]
        return
    for z, f, e in zip(pop, fitness, energies, strict=True):
        peaks, rms, cell = (np.asarray(x) for x in constraint_values(problem, jnp.asarray(z)))
        worst = max(peaks.max(), rms.max(), cell.max(), 0.0)
        if worst <= float(problem.slack):
            assert f == pytest.approx(e, rel=1e-12)
        else:
            assert f == pytest.approx(INFEASIBLE * (1.0 + worst), rel=1e-12)
    assert fitness[0] < INFEASIBLE <= fitness[-1]


def range_penalty(robot, reference, z) -> float:
    """RANGE_PENALTY x the mean square excess of θ1, θ2, θ3, θ3 − θ2 past their ranges,
    from the NumPy model's motion."""
    q = reference.motion(z)[0]
    angles = (q[:, 0], q[:, 1], q[:, 2], q[:, 2] - q[:, 1])
    ranges = robot.ranges
    excess = sum(np.maximum(np.maximum(lo - x, x - hi), 0.0) ** 2 for x, lo, hi in zip(angles, ranges.low, ranges.high, strict=False))
    return RANGE_PENALTY * float(np.mean(excess))


# ----------------------------------------------------------------------------- the fused loop

BYTES_PER_SAMPLE = {
    (8, 50, "none", "float32"): 165, (8, 50, "default", "float32"): 180,
    (600, 1000, "none", "float32"): 275, (600, 1000, "default", "float32"): 310,
    (8, 50, "none", "float64"): 300, (8, 50, "default", "float64"): 340,
    (600, 1000, "none", "float64"): 500, (600, 1000, "default", "float64"): 560,
}  # fmt: skip
"""Bounds on XLA's bytes accessed per trajectory-sample of the compiled population fitness
(``jaxpallet.search.cost``; with jaxlib 0.10.2 on x86-64: 144, 156, 232 and 264 in float32,
the searches' precision; 287, 312, 453 and 516 in float64). The model and its integrals
run in one fused loop: a change that makes XLA write the model's values to memory between
loops (a second reduction over the samples, a library fusion of the synthesis product with
what follows it) costs 100 to 800 bytes a sample and fails here."""


@pytest.mark.parametrize(("M", "P", "limits", "precision"), list(BYTES_PER_SAMPLE))
def test_population_fitness_stays_fused(robot, task, M, P, limits, precision):
    problem = jp.make_problem(robot, task, M, limits={"none": NONE, "default": DEFAULT}[limits])
    pop = jnp.asarray(np.random.default_rng(0).normal(scale=0.02, size=(P, problem.dim)))
    cost = evaluator_cost(problem, pop, precision)
    bound = BYTES_PER_SAMPLE[(M, P, limits, precision)]
    assert cost["bytes"] <= bound, (
        f"M = {M}, population {P}, limits {limits}, {precision}: {cost['bytes']:.0f} bytes per trajectory-sample, over the bound "
        f"{bound}: the model no longer runs in one fused loop (see jaxpallet/search/programs.py)"
    )
    assert cost["flops"] > 0 and cost["transcendentals"] > 0
