"""Synthesis of q, q̇, q̈ and jerk from Fourier coefficients (eq 64-79), exact and analytic.

On a time grid, either a matrix product with the basis functions (``"matmul"``, O(N M))
or one complex FFT of length 2N (``"fft"``, O(N log N), midpoint grids only); ``"auto"``
picks by M (see experiments/bench/synthesis.py). At arbitrary times,
:func:`evaluate_at`. The wrist, which the energy model does not carry, follows the 3-4-5
law beside the three Fourier joints (:func:`with_wrist`).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet._pytree import array_module, pytree_dataclass
from jaxpallet.errors import ConfigError
from jaxpallet.motion.fourier import FourierFamily, along_last, coefficients
from jaxpallet.motion.grid import TimeGrid
from jaxpallet.motion.polynomial import polynomial
from jaxpallet.motion.sampled import Motion

FFT_ABOVE_M = 800
"""``synthesis="auto"`` uses the FFT above this order and the matrix product at or below
it. Measured by experiments/bench/synthesis.py (population 50, 2-core CPU): the matrix
product is faster at every order up to 600 (121.6 against 137.7 ms per population energy
at M = 600), the FFT from about M = 1000 (231.9 against 273.5 ms; 384.8 against 641.3 ms
at M = 1600)."""
ONE_TRAJECTORY_FFT_ABOVE_M = 64
"""One trajectory's refinement (value and gradient of a single decision vector) uses the
FFT above this bucket order: there the matrix product reads a basis of N x 2 (M + 1)
float64 twice an evaluation (forward and back) for twelve series, which costs more than
twelve FFTs. Measured by experiments/bench/synthesis.py (its second table: one L-BFGS stage
under the default limits, 2-core CPU; experiments/results/synthesis_one.txt), matrix
product / FFT time per evaluation over three runs: 0.6-1.4 at M = 16-64 (either way), 1.1-1.5
at 128, 1.1-1.3 at 256, 1.7-2.2 at 400, 1.7-2.6 at 600 (18-26 against 10-11 ms). A
population (many vectors a product) keeps :data:`FFT_ABOVE_M`."""
SYNTHESES = ("auto", "matmul", "fft")
SEPARATE_PRODUCTS_MAX_ORDER = 64
""":func:`synthesize_series` makes each series with its own matrix product up to this
bucket order, and all of them with one product above it. Value and gradient of the
objective of one trajectory, limits off / default limits, median ms on the 2-core CPU
(the loop of experiments/bench/gradient.py with either choice forced, before the objective
shared the constraints' synthesis): separate products 0.7 / 1.5 at
M = 8, 0.7 / 2.4 at M = 32, 2.1 / 2.5 at M = 128, 4.3 / 8.1 at M = 256; one product 1.1 /
1.7, 0.8 / 2.2, 1.2 / 1.9, 2.2 / 4.4."""


def _derivative_coefficients(family: FourierFamily, c: jax.Array) -> tuple[jax.Array, jax.Array]:
    """c (…, L) → (cos-series, sin-series) coefficients (…, 4, Mb+1) of q, q̇, q̈, jerk.

    Index n of each series is harmonic n (n = 0 only in the cos series).
    """
    w = family.omega0
    a = jnp.concatenate([c[..., :1], c[..., 1::2]], axis=-1)  # a0..aM
    b = jnp.concatenate([jnp.zeros_like(c[..., :1]), c[..., 2::2]], axis=-1)  # 0, b1..bM
    nw = along_last(jnp.arange(a.shape[-1], dtype=c.dtype) * w, a)
    # d/dt: a cos -> -nw a sin; b sin -> nw b cos.
    cos_s = jnp.stack([a, nw * b, -(nw**2) * a, -(nw**3) * b], axis=-2)
    sin_s = jnp.stack([b, -nw * a, -(nw**2) * b, nw**3 * a], axis=-2)
    return cos_s, sin_s


@pytree_dataclass
class SynthesisBasis:
    """Basis functions on a grid for the matrix-product synthesis: ``table`` (N, 2 (Mb + 1))
    holds cos nω0t then sin nω0t, so the synthesis is one matrix product. Empty (0, 0) for
    the FFT synthesis."""

    table: jax.Array


EMPTY_BASIS = SynthesisBasis(table=np.zeros((0, 0)))
"""The basis of the FFT synthesis (it needs none)."""


def basis_at(family: FourierFamily, t: jax.Array) -> SynthesisBasis:
    """The matrix-product basis at times t (n,)."""
    xp = array_module(t, family.duration)
    t = xp.asarray(t)
    nt = xp.outer(t, xp.arange(family.bucket + 1, dtype=t.dtype)) * (np.pi / xp.asarray(family.duration))
    return SynthesisBasis(table=xp.concatenate([xp.cos(nt), xp.sin(nt)], axis=-1))


def synthesis_basis(family: FourierFamily, grid: TimeGrid, method: str) -> SynthesisBasis:
    """The basis for ``method`` on a grid (empty for the FFT), held by the device: computed
    on the host when the grid is (NumPy's values), it is copied once here, not into every
    program run that reads it (at M = 600 on 4800 samples the table is 46 MB, and copying
    it made a report-grid evaluation 8 times slower)."""
    if method == "fft":
        return EMPTY_BASIS
    return SynthesisBasis(table=jnp.asarray(basis_at(family, grid.t).table))


def resolve_synthesis(method: str, M: int) -> str:
    """The synthesis method for order M: ``auto`` is the faster one measured here."""
    if method == "auto":
        return "fft" if M > FFT_ABOVE_M else "matmul"
    if method not in SYNTHESES:
        raise ConfigError(f"trajectory.synthesis = {method!r} must be auto, matmul or fft")
    return method


def _series_matmul(basis: SynthesisBasis, cos_s: jax.Array, sin_s: jax.Array) -> jax.Array:
    return jnp.einsum("tn,...n->...t", basis.table, jnp.concatenate([cos_s, sin_s], axis=-1))


def _series_fft(n_samples: int, cos_s: jax.Array, sin_s: jax.Array) -> jax.Array:
    """Σ α_n cos(πn(k+½)/N) + Σ β_n sin(πn(k+½)/N) on the midpoint grid, by one FFT.

    Both series are the real part of Σ (α_n − i β_n) e^{iπn(2k+1)/(2N)}
    = Re[2N · IFFT_{2N}((α_n − i β_n) e^{iπn/(2N)})]_k, k < N: one complex inverse FFT of
    length 2N per joint and derivative, O(N log N).
    """
    N, m1 = n_samples, cos_s.shape[-1]
    if m1 > N:
        raise ConfigError(f"FFT synthesis needs more samples ({N}) than harmonics ({m1 - 1})")
    n = jnp.arange(m1, dtype=cos_s.dtype)
    twiddle = along_last(jnp.exp(1j * jnp.pi * n / (2 * N)), cos_s)
    x = jnp.zeros((*cos_s.shape[:-1], 2 * N), jnp.complex128).at[..., :m1].set((cos_s - 1j * sin_s) * twiddle)
    return (2.0 * N) * jnp.fft.ifft(x, axis=-1)[..., :N].real


def synthesize_rows(
    family: FourierFamily, basis: SynthesisBasis, c: jax.Array, n_samples: int, method: str, derivatives: int = 4
) -> jax.Array:
    """The first ``derivatives`` of q, q̇, q̈, jerk on the grid from coefficients c (J, L),
    as rows (J, derivatives, N): time is the minor axis, so each joint's quantity is a
    contiguous row (the evaluator's layout). ``method="fft"`` requires the midpoint grid
    of :meth:`TimeGrid.midpoint`."""
    cos_s, sin_s = (x[..., :derivatives, :] for x in _derivative_coefficients(family, c))  # (J, K, Mb+1)
    if method == "fft":
        return _series_fft(n_samples, cos_s, sin_s)
    return _series_matmul(basis, cos_s, sin_s)


def synthesize_series(
    family: FourierFamily, basis: SynthesisBasis, c: jax.Array, n_samples: int, method: str, derivatives: int = 4
) -> tuple[tuple[jax.Array, ...], ...]:
    """:func:`synthesize_rows` as separate (N,) arrays: ``out[k][j]`` is derivative k of
    joint j.

    Up to :data:`SEPARATE_PRODUCTS_MAX_ORDER` the matrix-product synthesis makes each with
    its own product (the basis times that series' coefficients), so that nothing slices one
    large result: the reverse-mode derivative of a slice pads its cotangent back to the
    whole, and XLA then evaluates the gradient's whole per-sample graph once for every row
    it pads into. Above it one product makes all rows (a basis of many harmonics is read
    once, not once per row), and they are sliced from it."""
    if method == "fft" or family.bucket > SEPARATE_PRODUCTS_MAX_ORDER:
        rows = synthesize_rows(family, basis, c, n_samples, method, derivatives)
        return tuple(tuple(rows[j, k] for j in range(rows.shape[0])) for k in range(derivatives))
    cos_s, sin_s = _derivative_coefficients(family, c)
    series = jnp.concatenate([cos_s, sin_s], axis=-1)  # (J, 4, 2 (Mb+1))
    return tuple(tuple(jnp.einsum("n,tn->t", series[j, k], basis.table) for j in range(series.shape[0])) for k in range(derivatives))


def _columns(y: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
    """Rows (J, 4, n) → q, q̇, q̈, jerk, each (n, J)."""
    y = jnp.moveaxis(y, -1, 0)  # (n, J, 4)
    return y[..., 0], y[..., 1], y[..., 2], y[..., 3]


def synthesize(
    family: FourierFamily, basis: SynthesisBasis, c: jax.Array, n_samples: int, method: str
) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
    """q, q̇, q̈, jerk on the grid from coefficients c (J, L): each (N, J).

    ``method="fft"`` requires the midpoint grid of :meth:`TimeGrid.midpoint`.
    """
    return _columns(synthesize_rows(family, basis, c, n_samples, method))


def evaluate_at(family: FourierFamily, c: jax.Array, t: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
    """q, q̇, q̈, jerk at arbitrary times t (n,) from coefficients c (J, L): each (n, J)."""
    return _columns(_series_matmul(basis_at(family, t.astype(c.dtype)), *_derivative_coefficients(family, c)))


def with_wrist(
    joints: tuple[jax.Array, jax.Array, jax.Array, jax.Array],
    q0: jax.Array,
    qf: jax.Array,
    duration: jax.Array,
    t: jax.Array,
    law: str = "poly345",
) -> Motion:
    """The Motion (N, 4) of the three Fourier joints ``joints`` = (q, q̇, q̈, jerk), each
    (N, 3), and the wrist on a polynomial law (3-4-5, or 4-5-6-7 when the Fourier joints
    have zero jerk at both ends) from q0[3] to qf[3] (q0, qf of shape (4,))."""
    q, qd, qdd, jerk = joints
    return Motion(q=q, qd=qd, qdd=qdd, jerk=jerk).joined(polynomial(law, q0[3:], qf[3:], duration, t))


def evaluate_chunked(family: FourierFamily, c: jax.Array, t: jax.Array, chunk: int = 4096) -> tuple[jax.Array, ...]:
    """:func:`evaluate_at` on many times (a dense grid), ``chunk`` times at a time (the
    basis of one chunk is (chunk, M_b + 1)); each output (n, J)."""
    n = t.shape[0]
    pad = (-n) % chunk
    tt = jnp.concatenate([t, jnp.full((pad,), t[-1])]).reshape(-1, chunk)
    out = jax.lax.map(lambda ti: evaluate_at(family, c, ti), tt)
    return tuple(y.reshape(-1, y.shape[-1])[:n] for y in out)


@jax.jit
def boundary_error(family: FourierFamily, z: jax.Array, q0: jax.Array, qf: jax.Array) -> jax.Array:
    """The largest violation of the six constraints, over joints: rad, rad/s, rad/s² mixed."""
    c = coefficients(family, z, q0, qf)
    q, qd, qdd, _ = evaluate_at(family, c, jnp.stack([jnp.zeros(()), family.duration]))
    target = jnp.stack([q0, qf])
    return jnp.max(jnp.abs(jnp.stack([q - target, qd, qdd])))


def dense(family: FourierFamily, c: jax.Array, n: int) -> tuple[jax.Array, tuple[jax.Array, ...]]:
    """q, q̇, q̈, jerk on a dense grid: the midpoints of ``n`` equal cells (by FFT) and both
    ends. Returns (t (n + 2,), (q, q̇, q̈, jerk) each (n + 2, J)), times increasing."""
    inner = synthesize(family, EMPTY_BASIS, c, n, "fft")
    ends = evaluate_at(family, c, jnp.stack([jnp.zeros(()), family.duration]))
    t = jnp.concatenate([jnp.zeros((1,)), TimeGrid.midpoint(family.duration, n).t, family.duration[None]])
    return t, tuple(jnp.concatenate([e[:1], y, e[1:]]) for y, e in zip(inner, ends, strict=True))
