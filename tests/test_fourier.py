"""The constrained Fourier family: exact constraints, exact derivatives, exact embedding."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.motion import fourier, synthesis

T = 3.5


@pytest.fixture(scope="module")
def ends(robot, task):
    q0, qf = jp.joint_boundary(robot, task)
    return q0[:3], qf[:3]


@pytest.mark.parametrize("M", [3, 8, 600])
def test_boundary_constraints_hold_exactly(M, ends):
    q0, qf = ends
    fam = fourier.make_family(M, T)
    rng = np.random.default_rng(M)
    for scale in (0.01, 1.0):
        z = jnp.asarray(rng.normal(scale=scale, size=(3, fourier.n_free(M))))
        c = fourier.coefficients(fam, z, q0, qf)
        q, qd, qdd, _ = synthesis.evaluate_at(fam, c, jnp.array([0.0, T]))
        np.testing.assert_allclose(np.asarray(q), np.stack([q0, qf]), atol=1e-9, rtol=0)
        np.testing.assert_allclose(np.asarray(qd), 0.0, atol=1e-9)
        np.testing.assert_allclose(np.asarray(qdd), 0.0, atol=1e-9)
        assert float(synthesis.boundary_error(fam, z, q0, qf)) < 1e-9


def test_free_values_per_joint():
    assert [fourier.n_free(M) for M in (3, 8, 600)] == [1, 11, 1195]
    with pytest.raises(jp.ConfigError, match=r"trajectory\.M = 2 must be a whole number >= 3"):
        fourier.make_family(2, T)


@pytest.mark.parametrize("M", [3, 8, 600])
def test_synthesised_derivatives_equal_autodiff(M, ends):
    q0, qf = ends
    fam = fourier.make_family(M, T)
    c = fourier.coefficients(fam, jnp.asarray(np.random.default_rng(0).normal(scale=0.05, size=(3, fourier.n_free(M)))), q0, qf)
    t = jnp.linspace(0.1, 3.4, 9)
    q_of_t = lambda s: synthesis.evaluate_at(fam, c, s[None])[0][0]
    d1 = jax.jacfwd(q_of_t)
    d2 = jax.jacfwd(d1)
    d3 = jax.jacfwd(d2)
    _, qd, qdd, jerk = synthesis.evaluate_at(fam, c, t)
    for synthesised, derivative in ((qd, d1), (qdd, d2), (jerk, d3)):
        ad = jax.vmap(derivative)(t)
        np.testing.assert_allclose(np.asarray(synthesised), np.asarray(ad), rtol=1e-10, atol=1e-10 * float(jnp.abs(ad).max()))


@pytest.mark.parametrize("M", [8, 100])
def test_matmul_and_fft_synthesis_agree(M, ends):
    q0, qf = ends
    fam = fourier.make_family(M, T)
    c = fourier.coefficients(fam, jnp.asarray(np.random.default_rng(1).normal(scale=0.05, size=(3, fourier.n_free(M)))), q0, qf)
    n = fourier.samples_for_order(M)
    grid = jp.TimeGrid.midpoint(T, n)
    a = synthesis.synthesize(fam, synthesis.synthesis_basis(fam, grid, "matmul"), c, n, "matmul")
    b = synthesis.synthesize(fam, synthesis.synthesis_basis(fam, grid, "fft"), c, n, "fft")
    for x, y in zip(a, b, strict=True):
        np.testing.assert_allclose(np.asarray(x), np.asarray(y), rtol=0, atol=1e-11 * float(jnp.abs(x).max()))


def test_lower_order_embeds_exactly(ends):
    q0, qf = ends
    small = fourier.make_family(7, T)
    z = jnp.asarray(np.random.default_rng(2).normal(scale=0.1, size=(3, fourier.n_free(7))))
    for large in (fourier.make_family(8, T), fourier.make_family(8, T, bucket=16)):
        z_large = fourier.embed(small, large, z, q0, qf)
        t = jnp.linspace(0.0, T, 50)
        a = synthesis.evaluate_at(small, fourier.coefficients(small, z, q0, qf), t)
        b = synthesis.evaluate_at(large, fourier.coefficients(large, z_large, q0, qf), t)
        for x, y in zip(a, b, strict=True):
            np.testing.assert_allclose(np.asarray(y), np.asarray(x), atol=1e-12)


def test_bucket_padding_changes_nothing(ends):
    """The family of order M inside a bucket gives the motion it gives alone."""
    q0, qf = ends
    alone, padded = fourier.make_family(9, T), fourier.make_family(9, T, bucket=32)
    z = jnp.asarray(np.random.default_rng(3).normal(scale=0.1, size=(3, fourier.n_free(9))))
    z_pad = jnp.concatenate([z, jnp.asarray(np.random.default_rng(4).normal(size=(3, fourier.n_free(32) - fourier.n_free(9))))], axis=-1)
    t = jnp.linspace(0.0, T, 40)
    a = synthesis.evaluate_at(alone, fourier.coefficients(alone, z, q0, qf), t)
    b = synthesis.evaluate_at(padded, fourier.coefficients(padded, z_pad, q0, qf), t)  # extra values are masked
    for x, y in zip(a, b, strict=True):
        np.testing.assert_allclose(np.asarray(y), np.asarray(x), atol=1e-12)


def test_truncation_fits_the_motion_on_the_move_and_keeps_the_constraints(ends):
    """``truncate``: a motion of order 7 embedded into order 9 (bucket 16) comes back as
    itself; any order-9 motion truncated to 7 meets the rest-to-rest constraints exactly
    and its acceleration on [0, T] is the least-squares fit (no order-7 motion nearer)."""
    q0, qf = ends
    small, large = fourier.make_family(7, T, bucket=16), fourier.make_family(9, T, bucket=16)
    z7 = jnp.asarray(np.random.default_rng(5).normal(scale=0.1, size=(3, small.dim_per_joint))) * small.free_mask[None, :]
    back = fourier.truncate(large, small, fourier.embed(small, large, z7, q0, qf), q0, qf)
    np.testing.assert_allclose(np.asarray(back), np.asarray(z7), atol=1e-10)
    z9 = jnp.asarray(np.random.default_rng(6).normal(scale=0.1, size=(3, large.dim_per_joint))) * large.free_mask[None, :]
    cut = fourier.truncate(large, small, z9, q0, qf)
    assert float(synthesis.boundary_error(small, cut, q0, qf)) < 1e-9
    t = (jnp.arange(400) + 0.5) * (T / 400)
    acc = lambda fam, z: synthesis.evaluate_at(fam, fourier.coefficients(fam, z, q0, qf), t)[2]
    miss = lambda z: float(jnp.sum((acc(small, z) - acc(large, z9)) ** 2))
    rng = np.random.default_rng(7)
    for _ in range(5):  # any other order-7 motion is farther
        assert miss(cut) < miss(cut + 1e-3 * jnp.asarray(rng.normal(size=cut.shape)) * small.free_mask[None, :])


@pytest.mark.parametrize(("M", "kept"), [(64, 5e-4), (50, 2e-3)])
def test_an_optimum_truncated_one_order_keeps_its_energy(robot, task, M, kept):
    """An optimum of order M (default limits; the best-known answers of 2026-12-16, kept in
    tests/data/truncation) truncated to M - 1 by the fit keeps its energy (to 0.05% at
    M = 64, 0.2% at M = 50, whose coefficients are 100 times larger); cutting its
    coefficients at M - 1 and projecting them back onto the constraints (the family's own
    projection) costs over ten times as much (its harmonics cancel on [0, T])."""
    from pathlib import Path

    limits = jp.limits_spec(None)
    high, low = (jp.make_problem(robot, task, m, samples=4800, limits=limits) for m in (M, M - 1))
    data = np.load(Path(__file__).parent / "data" / "truncation" / f"paper_default_M{M}.npz")
    z = jnp.asarray(data[data.files[0]]).reshape(3, -1)
    e = float(jp.total_energy(high, z.reshape(-1)))
    fitted = fourier.truncate(high.family, low.family, z, low.q0[:3], low.qf[:3]).reshape(-1)
    projected = fourier.embed(high.family, low.family, z, low.q0[:3], low.qf[:3]).reshape(-1)
    lost = float(jp.total_energy(low, fitted)) / e - 1.0
    assert lost < kept
    assert float(jp.total_energy(low, projected)) / e - 1.0 > 10 * max(lost, 1e-4)
