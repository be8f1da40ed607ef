"""The energy model on the paper's 3-4-5 task."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxpallet as jp


def test_friction_energy_of_the_345_task(motion345, robot):
    grid, m = motion345
    e = jp.energy(robot, grid, m.q, m.qd, m.qdd)
    np.testing.assert_allclose(np.asarray(e.friction), [896.2, 70.78, 17.22], rtol=3e-3)


def test_energy_fields(motion345, robot):
    """Each field against its definition, computed here from the torques (eq 53-57)."""
    grid, m = motion345
    e = jp.energy(robot, grid, m.q, m.qd, m.qdd)
    for name in jp.ENERGY_FIELDS:
        assert getattr(e, name).shape == (3,)
    tau = np.asarray(jp.inverse_dynamics(robot, m.q[:, :3], m.qd[:, :3], m.qdd[:, :3]))  # joint side, N·m
    qd, w = np.asarray(m.qd[:, :3]), np.asarray(grid.weights)
    n, kt, R = (np.asarray(x) for x in (robot.drive.gear_ratio, robot.drive.torque_constant, robot.drive.winding_resistance))
    work = w @ (tau * qd)  # signed ∫ τ θ̇ dt
    np.testing.assert_allclose(np.asarray(e.mechanical), w @ np.abs(tau * qd), rtol=1e-12)
    np.testing.assert_allclose(np.asarray(e.copper), w @ ((tau / n / kt) ** 2 * R), rtol=1e-12)
    # On the 3-4-5 move each joint's power keeps one sign (the elbow's is negative: it is
    # lowered), so what it spends is exactly the size of its net work.
    np.testing.assert_allclose(np.asarray(e.mechanical), np.abs(work), rtol=1e-12)
    assert work[2] < 0 < work[0]
    np.testing.assert_allclose(np.asarray(e.total), np.asarray(e.mechanical + e.copper), rtol=1e-14)
    np.testing.assert_allclose(np.asarray(e.dissipation), np.asarray(e.friction + e.copper), rtol=1e-14)
    p = jp.power(robot, m.q[:, :3], m.qd[:, :3], m.qdd[:, :3])
    assert p.mechanical.shape == (grid.size, 3)
    np.testing.assert_allclose(np.asarray(grid.integrate(p.mechanical)), np.asarray(e.mechanical), rtol=1e-12)


def test_braking_is_spent_not_returned(motion345, robot, task):
    """No regeneration (eq 57's |·|): a motion that swings back and forth spends more than
    its net work, by the braking energy it throws away."""
    grid, m = motion345

    def q_of_t(t):  # 3-4-5 plus a swing with zero value, speed and acceleration at both ends
        u = t / task.duration
        swing = 8.0 * (u * (1 - u)) ** 3 * jnp.sin(4 * jnp.pi * u)
        return m.q[0, :3] + (m.q[-1, :3] - m.q[0, :3]) * u**3 * (10 - 15 * u + 6 * u**2) + swing

    qd_of_t = jax.jacfwd(q_of_t)
    q, qd, qdd = jax.vmap(q_of_t)(grid.t), jax.vmap(qd_of_t)(grid.t), jax.vmap(jax.jacfwd(qd_of_t))(grid.t)
    e = jp.energy(robot, grid, q, qd, qdd)
    work = np.asarray(grid.integrate(jp.inverse_dynamics(robot, q, qd, qdd) * qd))
    assert np.all(np.asarray(e.mechanical) >= np.abs(work) * (1 - 1e-12))
    # The elbow now drives and brakes in turn: 140 J spent for 98 J of net work.
    assert float(e.mechanical[2]) > abs(work[2]) + 30.0


def test_energy_broadcasts_over_motions(motion345, robot):
    """Leading axes of q are motions: a stack of two gives each one's energy."""
    grid, m = motion345
    slow = jp.poly345(m.q[0], m.q[-1], 7.0, grid.t)  # half the speed: another motion on the same samples
    stacked = jp.energy(robot, grid, jnp.stack([m.q, slow.q]), jnp.stack([m.qd, slow.qd]), jnp.stack([m.qdd, slow.qdd]))
    assert stacked.total.shape == (2, 3)
    np.testing.assert_allclose(np.asarray(stacked.total[0]), np.asarray(jp.energy(robot, grid, m.q, m.qd, m.qdd).total), rtol=1e-12)
    np.testing.assert_allclose(
        np.asarray(stacked.total[1]), np.asarray(jp.energy(robot, grid, slow.q, slow.qd, slow.qdd).total), rtol=1e-12
    )


@pytest.mark.parametrize("n", [500, 1000])
def test_quadrature_converged(robot, task, boundary, n):
    """Doubling the samples changes no total by more than 1e-4 relative (in fact, no energy
    of any joint by more than 1e-6)."""
    q0, qf = boundary

    def totals(k):
        grid = jp.TimeGrid.midpoint(task.duration, k)
        m = jp.poly345(q0, qf, task.duration, grid.t)
        e = jp.energy(robot, grid, m.q, m.qd, m.qdd)
        return np.array([np.asarray(getattr(e, f)) for f in jp.ENERGY_FIELDS if f != "useful"])

    a, b = totals(n), totals(2 * n)
    assert np.max(np.abs(b / a - 1.0)) < 1e-6


def test_trapezoid_on_plain_times_agrees(robot, task, boundary, motion345):
    """A plain time array (trapezoid rule, first order at the rest endpoints) agrees with
    the midpoint grid to 1e-4."""
    q0, qf = boundary
    t = np.linspace(0.0, float(task.duration), 4001)
    m = jp.poly345(q0, qf, task.duration, t)
    e_trap = jp.energy(robot, t, m.q, m.qd, m.qdd)
    grid, mm = motion345
    e_mid = jp.energy(robot, grid, mm.q, mm.qd, mm.qdd)
    np.testing.assert_allclose(np.asarray(e_trap.total), np.asarray(e_mid.total), rtol=1e-4)
