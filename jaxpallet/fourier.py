"""The constrained Fourier-series motion law (eq 60-79, MODEL.md §7).

Per joint, θ(t) = a0 + Σ_{n=1..M} (a_n cos nω0t + b_n sin nω0t), ω0 = π/T. Rest to rest
means six linear constraints per joint (eq 62-63, 74): θ, θ̇, θ̈ at t = 0 and t = T. With
sin nω0t = 0 and cos nω0t = (−1)^n at both ends they read

    a0 + Σ a_n = θ0,     a0 + Σ (−1)^n a_n = θf,      (position)
    Σ n b_n = 0,         Σ (−1)^n n b_n = 0,          (velocity)
    Σ n² a_n = 0,        Σ (−1)^n n² a_n = 0,         (acceleration)

leaving 2M + 1 − 6 = 2M − 5 free values per joint (M ≥ 3).

Null-space parameterisation with per-harmonic scaling. Harmonic n's share of θ̈ grows
like n², so the coefficients are scaled, c = S c̃ with S = diag(1, n^−p, n^−p) (p = 2 by
default), before the null space is taken. With the QR factorisation (A S)ᵀ = Q R,

    c̃ = c̃_p(θ0, θf) + Q [0₆; z],       c̃_p = Q₆ R^−ᵀ b   (the minimum-norm solution)

so every decision vector z ∈ R^(2M−5) gives a motion that meets all six constraints
exactly, and Q's columns are orthonormal (a well-conditioned search space). Q is kept as
its six Householder reflectors, so applying it costs O(M), not O(M²).

Coefficients are stored interleaved, [a0, a1, b1, a2, b2, …], so the family of order M
sits inside a larger *bucket* M_b ≥ M as a zero-padded prefix: one compiled program serves
every M in a bucket, and the optimum for M − 1 embeds exactly in M's decision space
(:func:`embed`).

Synthesis of q, q̇, q̈ and jerk on a time grid is exact and analytic, by either a matrix
product with the basis functions (``"matmul"``, O(N M)) or one complex FFT of length 2N
(``"fft"``, O(N log N)); ``"auto"`` picks by M (see experiments/bench/synthesis.py).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet._pytree import field, pytree_dataclass
from jaxpallet.energy_model import DEFAULT_SAMPLES, TimeGrid
from jaxpallet.errors import ConfigError

N_CONSTRAINTS = 6
FFT_ABOVE_M = 800
"""``synthesis="auto"`` uses the FFT above this order and the matrix product at or below
it. Measured by experiments/bench/synthesis.py (population 50, 2-core CPU): the matrix
product is faster at every order up to 600 (121.6 against 137.7 ms per population energy
at M = 600), the FFT from about M = 1000 (231.9 against 273.5 ms; 384.8 against 641.3 ms
at M = 1600)."""


def n_free(M: int) -> int:
    """Free values per joint for order M: 2M − 5."""
    return 2 * M - 5


def samples_for_order(M: int, base: int = DEFAULT_SAMPLES, per_harmonic: int = 8) -> int:
    """Midpoint cells for order M: at least ``per_harmonic`` per half-period of the
    highest harmonic, never fewer than ``base``."""
    return max(base, per_harmonic * M)


def bucket_order(M: int, buckets: tuple[int, ...] | None = None) -> int:
    """The bucket for M: the smallest listed order ≥ M (M itself when ``buckets`` is None)."""
    if buckets is None:
        return M
    for b in sorted(buckets):
        if b >= M:
            return b
    raise ConfigError(f"trajectory.M = {M} exceeds the largest bucket {max(buckets)}")


def _positions(Mb: int) -> tuple[np.ndarray, np.ndarray]:
    """Harmonic number and cos/sin flag of each interleaved position, length 2 Mb + 1."""
    harmonic = np.concatenate([[0], np.repeat(np.arange(1, Mb + 1), 2)]).astype(float)
    is_cos = np.concatenate([[True], np.tile([True, False], Mb)])
    return harmonic, is_cos


def constraint_matrix(M: int, scale_power: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """A S (6, 2M + 1) in interleaved order, rows made dimensionless, and S's diagonal."""
    harmonic, is_cos = _positions(M)
    sgn = (-1.0) ** harmonic
    a, b = is_cos.astype(float), (~is_cos).astype(float)
    A = np.stack(
        [
            a,  # θ(0)
            a * sgn,  # θ(T)
            b * harmonic,  # θ̇(0) / ω0
            b * harmonic * sgn,  # θ̇(T) / ω0
            -a * harmonic**2,  # θ̈(0) / ω0²
            -a * harmonic**2 * sgn,  # θ̈(T) / ω0²
        ]
    )
    scale = np.where(harmonic > 0, np.maximum(harmonic, 1.0) ** (-scale_power), 1.0)
    return A * scale[None, :], scale


def _householder_qr(X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Householder QR of X (L, k): reflectors v (k, L) with v[j, j] = 1, τ (k,), R (k, k)."""
    X = X.astype(float).copy()
    L, k = X.shape
    V, tau = np.zeros((k, L)), np.zeros(k)
    for j in range(k):
        x = X[j:, j]
        alpha = -np.copysign(np.linalg.norm(x), x[0])
        v = x.copy()
        v[0] -= alpha
        v /= v[0]
        t = 2.0 / (v @ v)
        X[j:, :] -= t * np.outer(v, v @ X[j:, :])
        V[j, j:], tau[j] = v, t
    return V, tau, np.triu(X[:k, :k])


def _along_last(v: jax.Array, like: jax.Array) -> jax.Array:
    """v (n,) shaped to broadcast along the last axis of ``like`` (no implicit rank promotion)."""
    return jnp.reshape(v, (1,) * (like.ndim - v.ndim) + v.shape)


def _apply_q(V: jax.Array, tau: jax.Array, x: jax.Array) -> jax.Array:
    """Q x for Q = H0 H1 … H5, x (..., L)."""
    for j in reversed(range(V.shape[0])):
        x = x - tau[j] * (x @ V[j])[..., None] * _along_last(V[j], x)
    return x


def _apply_qt(V: jax.Array, tau: jax.Array, x: jax.Array) -> jax.Array:
    """Qᵀ x, x (..., L)."""
    for j in range(V.shape[0]):
        x = x - tau[j] * (x @ V[j])[..., None] * _along_last(V[j], x)
    return x


@pytree_dataclass
class FourierFamily:
    """The rest-to-rest Fourier family of order M inside a bucket of order M_b.

    Leaves (all float64, shapes from M_b, so one compilation serves a whole bucket):
      reflectors (6, L), tau (6,): Q as Householder reflectors, L = 2 M_b + 1;
      particular (2, L): c̃_p = particular[0] θ0 + particular[1] θf;
      scale (L,): S; harmonic (L,): n per position; is_cos (L,): 1 for a_n, 0 for b_n;
      free_mask (K,): 1 for the 2M − 5 free values in use, K = 2 M_b − 5;
      order (): M; duration (): T.
    """

    reflectors: jax.Array
    tau: jax.Array
    particular: jax.Array
    scale: jax.Array
    harmonic: jax.Array
    is_cos: jax.Array
    free_mask: jax.Array
    order: jax.Array
    duration: jax.Array
    bucket: int = field(static=True, default=0)
    scale_power: float = field(static=True, default=2.0)

    @property
    def omega0(self) -> jax.Array:
        """ω0 = π / T, rad/s."""
        return jnp.pi / self.duration

    @property
    def dim_per_joint(self) -> int:
        """Decision values per joint in the bucket, 2 M_b − 5."""
        return n_free(self.bucket)


def make_family(M: int, duration: float, bucket: int | None = None, scale_power: float = 2.0) -> FourierFamily:
    """Build the family of order ``M`` (≥ 3) for duration T, padded to ``bucket`` ≥ M."""
    M = int(M)
    if M < 3:
        raise ConfigError(f"trajectory.M = {M} must be >= 3 (six constraints need 2M + 1 > 6 coefficients)")
    Mb = M if bucket is None else int(bucket)
    if Mb < M:
        raise ConfigError(f"bucket {Mb} is smaller than trajectory.M = {M}")
    if not np.isfinite(duration) or duration <= 0:
        raise ConfigError(f"task.duration = {duration} s must be > 0")
    AS, _scale = constraint_matrix(M, scale_power)
    V, tau, R = _householder_qr(AS.T)
    L, Lb = 2 * M + 1, 2 * Mb + 1
    # Minimum-norm particular solutions for unit θ0 and unit θf: c̃ = Q₆ R^-ᵀ b.
    y = np.linalg.solve(R.T, np.eye(N_CONSTRAINTS)[:, :2])  # (6, 2)
    Q6 = np.eye(L)[:N_CONSTRAINTS]  # rows Q e_j, j < 6, by the reflectors (NumPy: setup code)
    for j in reversed(range(N_CONSTRAINTS)):
        Q6 = Q6 - tau[j] * np.outer(Q6 @ V[j], V[j])
    particular = y.T @ Q6
    pad = lambda a: np.concatenate([a, np.zeros((*a.shape[:-1], Lb - L))], axis=-1)
    harmonic, is_cos = _positions(Mb)
    _, scale_b = constraint_matrix(Mb, scale_power)
    return FourierFamily(
        reflectors=jnp.asarray(pad(V)),
        tau=jnp.asarray(tau),
        particular=jnp.asarray(pad(particular)),
        scale=jnp.asarray(scale_b),
        harmonic=jnp.asarray(harmonic),
        is_cos=jnp.asarray(is_cos.astype(float)),
        free_mask=jnp.asarray((np.arange(n_free(Mb)) < n_free(M)).astype(float)),
        order=jnp.asarray(float(M)),
        duration=jnp.asarray(float(duration)),
        bucket=Mb,
        scale_power=float(scale_power),
    )


def scaled_coefficients(family: FourierFamily, z: jax.Array, q0: jax.Array, qf: jax.Array) -> jax.Array:
    """c̃ = c̃_p + Q [0; z]: (J, L) scaled coefficients from z (J, K) and θ0, θf (J,)."""
    z = z * _along_last(family.free_mask, z)
    x = jnp.concatenate([jnp.zeros((*z.shape[:-1], N_CONSTRAINTS), z.dtype), z], axis=-1)
    x = _apply_q(family.reflectors, family.tau, x)
    return _particular_added(family, x, q0, qf, 1.0)


def _particular_added(family: FourierFamily, x: jax.Array, q0: jax.Array, qf: jax.Array, sign: float) -> jax.Array:
    """x ± c̃_p(θ0, θf), x (J, L), θ0 and θf (J,)."""
    p0, pf = _along_last(family.particular[0], x), _along_last(family.particular[1], x)
    return x + sign * (q0[..., None] * p0 + qf[..., None] * pf)


def coefficients(family: FourierFamily, z: jax.Array, q0: jax.Array, qf: jax.Array) -> jax.Array:
    """Physical coefficients c = S c̃, (J, L) interleaved [a0, a1, b1, a2, b2, …]."""
    ct = scaled_coefficients(family, z, q0, qf)
    return ct * _along_last(family.scale, ct)


def decision_from_coefficients(family: FourierFamily, c: jax.Array, q0: jax.Array, qf: jax.Array) -> jax.Array:
    """The z (J, K) whose motion has coefficients c (J, L), if c meets the constraints.

    Exact for any c in the family (e.g. a lower order's optimum padded with zeros): c̃ − c̃_p
    lies in the null space, whose orthonormal basis is Q's last columns.
    """
    ct = _particular_added(family, c / _along_last(family.scale, c), q0, qf, -1.0)
    z = _apply_qt(family.reflectors, family.tau, ct)[..., N_CONSTRAINTS:]
    return z * _along_last(family.free_mask, z)


def embed(small: FourierFamily, large: FourierFamily, z: jax.Array, q0: jax.Array, qf: jax.Array) -> jax.Array:
    """Carry z from a family of lower order into a larger one: the same motion, exactly."""
    c = coefficients(small, z, q0, qf)
    Lb = large.scale.shape[0]
    c = c[..., :Lb] if c.shape[-1] >= Lb else jnp.concatenate([c, jnp.zeros((*c.shape[:-1], Lb - c.shape[-1]))], axis=-1)
    return decision_from_coefficients(large, c, q0, qf)


# ----------------------------------------------------------------------------- synthesis


def _derivative_coefficients(family: FourierFamily, c: jax.Array) -> tuple[jax.Array, jax.Array]:
    """c (…, L) → (cos-series, sin-series) coefficients (…, 4, Mb+1) of q, q̇, q̈, jerk.

    Index n of each series is harmonic n (n = 0 only in the cos series).
    """
    w = family.omega0
    a = jnp.concatenate([c[..., :1], c[..., 1::2]], axis=-1)  # a0..aM
    b = jnp.concatenate([jnp.zeros_like(c[..., :1]), c[..., 2::2]], axis=-1)  # 0, b1..bM
    nw = _along_last(jnp.arange(a.shape[-1], dtype=c.dtype) * w, a)
    # d/dt: a cos -> -nw a sin; b sin -> nw b cos.
    cos_s = jnp.stack([a, nw * b, -(nw**2) * a, -(nw**3) * b], axis=-2)
    sin_s = jnp.stack([b, -nw * a, -(nw**2) * b, nw**3 * a], axis=-2)
    return cos_s, sin_s


@pytree_dataclass
class SynthesisBasis:
    """Basis functions on a grid for the matrix-product synthesis: cos nω0t, sin nω0t,
    each (N, Mb + 1). Empty (0, 0) arrays for the FFT synthesis."""

    cos: jax.Array
    sin: jax.Array


def synthesis_basis(family: FourierFamily, grid: TimeGrid, method: str) -> SynthesisBasis:
    if method == "fft":
        return SynthesisBasis(cos=jnp.zeros((0, 0)), sin=jnp.zeros((0, 0)))
    nt = jnp.outer(grid.t, jnp.arange(family.bucket + 1, dtype=grid.t.dtype)) * family.omega0
    return SynthesisBasis(cos=jnp.cos(nt), sin=jnp.sin(nt))


def resolve_synthesis(method: str, M: int) -> str:
    """The synthesis method for order M: ``auto`` is the faster one measured here."""
    if method == "auto":
        return "fft" if M > FFT_ABOVE_M else "matmul"
    if method not in ("matmul", "fft"):
        raise ConfigError(f"trajectory.synthesis = {method!r} must be auto, matmul or fft")
    return method


def _series_matmul(basis: SynthesisBasis, cos_s: jax.Array, sin_s: jax.Array) -> jax.Array:
    return jnp.einsum("tn,...n->...t", basis.cos, cos_s) + jnp.einsum("tn,...n->...t", basis.sin, sin_s)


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
    twiddle = _along_last(jnp.exp(1j * jnp.pi * n / (2 * N)), cos_s)
    x = jnp.zeros((*cos_s.shape[:-1], 2 * N), jnp.complex128).at[..., :m1].set((cos_s - 1j * sin_s) * twiddle)
    return (2.0 * N) * jnp.fft.ifft(x, axis=-1)[..., :N].real


def synthesize(
    family: FourierFamily, basis: SynthesisBasis, c: jax.Array, n_samples: int, method: str
) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
    """q, q̇, q̈, jerk on the grid from coefficients c (J, L): each (N, J).

    ``method="fft"`` requires the midpoint grid of :meth:`TimeGrid.midpoint`.
    """
    cos_s, sin_s = _derivative_coefficients(family, c)  # (J, 4, Mb+1)
    if method == "fft":
        y = _series_fft(n_samples, cos_s, sin_s)
    else:
        y = _series_matmul(basis, cos_s, sin_s)
    y = jnp.moveaxis(y, -1, 0)  # (N, J, 4)
    return y[..., 0], y[..., 1], y[..., 2], y[..., 3]


def evaluate_at(family: FourierFamily, c: jax.Array, t: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
    """q, q̇, q̈, jerk at arbitrary times t (n,) from coefficients c (J, L): each (n, J)."""
    cos_s, sin_s = _derivative_coefficients(family, c)
    nt = jnp.outer(t, jnp.arange(family.bucket + 1, dtype=c.dtype)) * family.omega0
    y = _series_matmul(SynthesisBasis(cos=jnp.cos(nt), sin=jnp.sin(nt)), cos_s, sin_s)
    y = jnp.moveaxis(y, -1, 0)
    return y[..., 0], y[..., 1], y[..., 2], y[..., 3]


@jax.jit
def boundary_error(family: FourierFamily, z: jax.Array, q0: jax.Array, qf: jax.Array) -> jax.Array:
    """The largest violation of the six constraints, over joints: rad, rad/s, rad/s² mixed."""
    c = coefficients(family, z, q0, qf)
    q, qd, qdd, _ = evaluate_at(family, c, jnp.stack([jnp.zeros(()), family.duration]))
    target = jnp.stack([q0, qf])
    return jnp.max(jnp.abs(jnp.stack([q - target, qd, qdd])))
