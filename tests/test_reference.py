"""The independent NumPy implementation (Kane's method) agrees with the JAX model (Lagrange)."""

import jax.numpy as jnp
import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.reference import numpy_model as reference


def _states(n, seed):
    rng = np.random.default_rng(seed)
    q = np.stack([rng.uniform(-np.pi, np.pi, n), rng.uniform(0.3, 1.5, n), rng.uniform(1.9, 3.0, n)], axis=-1)
    return q, rng.normal(size=(n, 3)), rng.normal(size=(n, 3))


def test_kane_equals_lagrange(robot):
    q, qd, qdd = _states(200, 0)
    ref = reference.rigid_torques(robot, q, qd, qdd)
    jx = np.asarray(jp.inverse_dynamics(robot, q, qd, qdd, friction=False, spring=False))
    np.testing.assert_allclose(jx, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())


def test_friction_and_spring_agree(robot):
    _, qd, _ = _states(200, 1)
    from jaxpallet.model.friction import motor_side_friction
    from jaxpallet.model.spring import spring_torque

    jx = np.asarray(jnp.stack([motor_side_friction(robot, jnp.asarray(v)) for v in qd]))
    np.testing.assert_allclose(jx, reference.motor_friction(robot, qd), rtol=1e-12)
    th2 = np.linspace(0.2, 1.6, 50)
    np.testing.assert_allclose(np.asarray(spring_torque(robot, jnp.asarray(th2))), reference.spring_torque(robot, th2), rtol=1e-12)


def test_345_energy_agrees(robot, motion345):
    grid, m = motion345
    e = jp.energy(robot, grid, m.q, m.qd, m.qdd)
    ref = reference.energy(robot, np.asarray(grid.weights), *(np.asarray(x)[:, :3] for x in (m.q, m.qd, m.qdd)))
    for field in jp.ENERGY_FIELDS:
        np.testing.assert_allclose(np.asarray(getattr(e, field)), ref[field], rtol=1e-9, err_msg=field)


@pytest.mark.parametrize("M", [8, 50])
def test_fourier_fitness_agrees(robot, task, M):
    problem = jp.make_problem(robot, task, M)
    fitness = reference.FourierFitness(robot, problem.family, problem.q0, problem.qf, problem.grid.size)
    rng = np.random.default_rng(M)
    for scale in (0.0, 0.02, 0.1):
        z = rng.normal(scale=scale, size=problem.dim)
        assert fitness(z) == pytest.approx(float(jp.total_energy(problem, jnp.asarray(z))), rel=1e-9)
