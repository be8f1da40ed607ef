"""Lagrangian dynamics: structure, conservation, friction and spring."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.model import friction


def _random_q(rng, n):
    return np.stack([rng.uniform(-np.pi, np.pi, n), rng.uniform(0.3, 1.5, n), rng.uniform(1.9, 3.0, n)], axis=-1)


def test_mass_matrix_symmetric_positive_definite(robot):
    q = _random_q(np.random.default_rng(0), 200)
    H = np.asarray(jp.mass_matrix(robot, q))
    assert H.shape == (200, 3, 3)
    np.testing.assert_allclose(H, np.swapaxes(H, -1, -2), atol=1e-12)
    assert np.linalg.eigvalsh(H).min() > 1.0  # kg m²: every direction carries real inertia


def test_inverse_dynamics_splits_into_H_and_G(robot):
    """τ(q, 0, q̈) − τ(q, 0, 0) = H q̈ and τ(q, 0, 0) = ∂V/∂q (friction, spring off)."""
    rng = np.random.default_rng(1)
    q, qdd = _random_q(rng, 20), rng.normal(size=(20, 3))
    zero = np.zeros_like(q)
    tau = lambda a, b, c: np.asarray(jp.inverse_dynamics(robot, a, b, c, friction=False, spring=False))
    H = np.asarray(jp.mass_matrix(robot, q))
    np.testing.assert_allclose(tau(q, zero, qdd) - tau(q, zero, zero), np.einsum("nij,nj->ni", H, qdd), atol=1e-9)
    dV = np.asarray(jax.vmap(jax.grad(lambda x: jp.potential_energy(robot, x)))(jnp.asarray(q)))
    np.testing.assert_allclose(tau(q, zero, zero), dV, atol=1e-9)


def _rest_to_rest(q0, qf, bump, T):
    """θ(t) = θ0 + Δ p(s) + b s³(1 − s)³: zero speed and acceleration at both ends."""

    def q_of_t(t):
        s = t / T
        p = s**3 * (10 - 15 * s + 6 * s**2)
        return q0 + (qf - q0) * p + bump * (s * (1 - s)) ** 3

    qd = jax.jacfwd(q_of_t)
    qdd = jax.jacfwd(qd)
    return jax.vmap(q_of_t), jax.vmap(qd), jax.vmap(qdd)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_work_equals_potential_energy_change(robot, seed):
    """With friction and spring off, a rest-to-rest motion does work ΔPE: ∫ τ·q̇ dt = ΔV."""
    rng = np.random.default_rng(seed)
    q0, qf = _random_q(rng, 2)
    qf[1] = q0[1] + 0.4  # lift the big arm: a real change of height
    bump = rng.normal(scale=20.0, size=3)
    T = 2.0
    grid = jp.TimeGrid.gauss_legendre(T, 200)  # smooth integrand: Gauss-Legendre is exact here
    q, qd, qdd = (f(grid.t) for f in _rest_to_rest(jnp.asarray(q0), jnp.asarray(qf), jnp.asarray(bump), T))
    tau = jp.inverse_dynamics(robot, q, qd, qdd, friction=False, spring=False)
    work = float(grid.integrate(jnp.sum(tau * qd, axis=-1)))
    dV = float(jp.potential_energy(robot, qf) - jp.potential_energy(robot, q0))
    assert abs(dV) > 10.0  # a real change of height, so the relative test means something
    assert work == pytest.approx(dV, rel=1e-6)
    # ... and the motion did real dynamic work on the way, far larger than the tolerance.
    assert float(grid.integrate(jnp.sum(jnp.abs(tau * qd), axis=-1))) > abs(dV) * 1.01


def _stribeck_np(w, mfc, mfs, ws, s):
    return (mfc + (mfs - mfc) * np.exp(-((w / ws) ** 2))) * np.sign(w) + s * w


def test_friction_follows_the_printed_equations(robot):
    """Motor-side friction equals eq 26-27 (waist) and eq 29/35 (shoulder, elbow), typed out."""
    p = {k: np.asarray(getattr(robot.friction, k)) for k in ("coulomb", "static", "stribeck_velocity", "viscous")}
    f = lambda j, w: _stribeck_np(w, p["coulomb"][j], p["static"][j], p["stribeck_velocity"][j], p["viscous"][j])
    n11, n12, n = 3.91, 35.61, 171.0
    for speed in (-0.7, -0.01, 0.002, 0.3, 1.2):
        qd = np.array([speed, speed, speed])
        got = np.asarray(friction.motor_side_friction(robot, jnp.asarray(qd)))
        waist = f(0, n11 * n12 * speed) + (-f(0, n12 * speed) + f(0, speed) / n12) / n11
        shoulder = f(1, n * speed) + f(1, speed) / n
        elbow = f(2, n * speed) + f(2, speed) / n
        np.testing.assert_allclose(got, [waist, shoulder, elbow], rtol=1e-13)
    # Joint side: F_S = τ_f n with the joint ratios of Table 7 (eq 36).
    qd = jnp.array([0.4, -0.2, 0.1])
    np.testing.assert_allclose(
        np.asarray(friction.joint_friction(robot, qd)),
        np.asarray(friction.motor_side_friction(robot, qd)) * [139.1, 171.0, 171.0],
        rtol=1e-14,
    )


def test_stage_signs_are_a_config_value(task):
    """The dissipative reading of eq 26 (+ on the intermediate shaft) gives 1096.8 J of
    waist friction on the 3-4-5 task, against 896.2 J as printed (docs/reference/model.md §3)."""
    robot = jp.load_robot(overrides={"drive.waist_stage_signs": [1.0, 1.0, 1.0]})
    q0, qf = jp.joint_boundary(robot, task)
    grid = jp.TimeGrid.midpoint(task.duration, 1000)
    m = jp.poly345(q0, qf, task.duration, grid.t)
    e = jp.energy(robot, grid, m.q, m.qd, m.qdd)
    assert float(e.friction[0]) == pytest.approx(1096.8, rel=1e-3)


def test_spring_lowers_the_shoulder_holding_torque(robot, boundary):
    zero = jnp.zeros(3)
    for q in boundary:
        with_spring = jp.inverse_dynamics(robot, q[:3], zero, zero, friction=False, spring=True)
        without = jp.inverse_dynamics(robot, q[:3], zero, zero, friction=False, spring=False)
        assert 0.0 < float(with_spring[1]) < 0.3 * float(without[1])  # still holds the arm up, with < 30% of the torque
        np.testing.assert_allclose(np.asarray(with_spring)[[0, 2]], np.asarray(without)[[0, 2]], atol=1e-12)


def test_inverse_dynamics_broadcasts(robot):
    rng = np.random.default_rng(3)
    q, qd, qdd = _random_q(rng, 6).reshape(2, 3, 3), rng.normal(size=(2, 3, 3)), rng.normal(size=(2, 3, 3))
    tau = np.asarray(jp.inverse_dynamics(robot, q, qd, qdd))
    assert tau.shape == (2, 3, 3)
    np.testing.assert_allclose(tau[1, 2], np.asarray(jp.inverse_dynamics(robot, q[1, 2], qd[1, 2], qdd[1, 2])), rtol=1e-13)


def test_energy_is_differentiable_in_robot_parameters(robot, motion345):
    grid, m = motion345

    def total(preload, resistance):
        r = robot.with_params({"spring.preload": preload, "drive.winding_resistance": resistance})
        return jnp.sum(jp.energy(r, grid, m.q, m.qd, m.qdd).total)

    g = jax.grad(total, argnums=(0, 1))(robot.spring.preload, robot.drive.winding_resistance)
    assert all(np.isfinite(float(x)) and float(x) != 0.0 for x in g)
    # Copper loss is linear in R, so dE/dR equals copper energy / R.
    e = jp.energy(robot, grid, m.q, m.qd, m.qdd)
    assert float(g[1]) == pytest.approx(float(jnp.sum(e.copper)) / float(robot.drive.winding_resistance), rel=1e-10)
