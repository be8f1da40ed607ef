"""The energy model on the paper's 3-4-5 task."""

import numpy as np
import pytest

import jaxpallet as jp


def test_friction_energy_of_the_345_task(motion345, robot):
    grid, m = motion345
    e = jp.energy(robot, grid, m.q, m.qd, m.qdd)
    np.testing.assert_allclose(np.asarray(e.friction), [896.2, 70.78, 17.22], rtol=3e-3)


def test_energy_fields(motion345, robot):
    grid, m = motion345
    e = jp.energy(robot, grid, m.q, m.qd, m.qdd)
    for name in jp.ENERGY_FIELDS:
        assert getattr(e, name).shape == (3,)
    # Mechanical energy is at least the work done: |τ θ̇| >= τ θ̇.
    p = jp.power(robot, m.q[:, :3], m.qd[:, :3], m.qdd[:, :3])
    assert p.mechanical.shape == (grid.size, 3)
    assert np.all(np.asarray(p.mechanical) >= 0) and np.all(np.asarray(p.copper) >= 0)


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
