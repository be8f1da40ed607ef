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
