"""The constrained Fourier-series motion law (eq 60-79, docs/reference/model.md §7).

Per joint, θ(t) = a0 + Σ_{n=1..M} (a_n cos nω0t + b_n sin nω0t), ω0 = π/T. Rest to rest
means six linear constraints per joint (eq 62-63, 74): θ, θ̇, θ̈ at t = 0 and t = T. With
sin nω0t = 0 and cos nω0t = (−1)^n at both ends they read

    a0 + Σ a_n = θ0,     a0 + Σ (−1)^n a_n = θf,      (position)
    Σ n b_n = 0,         Σ (−1)^n n b_n = 0,          (velocity)
    Σ n² a_n = 0,        Σ (−1)^n n² a_n = 0,         (acceleration)

leaving 2M + 1 − 6 = 2M − 5 free values per joint (M ≥ 3). With ``zero_jerk`` two more
make the jerk vanish at both ends (docs/reference/model.md §9),

    Σ n³ b_n = 0,        Σ (−1)^n n³ b_n = 0,          (jerk)

leaving 2M − 7 (M ≥ 4).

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

Synthesis of q, q̇, q̈ and jerk from the coefficients is :mod:`jaxpallet.motion.synthesis`.
"""

from __future__ import annotations

import dataclasses
import os
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet._pytree import pytree_dataclass
from jaxpallet.errors import ConfigError
from jaxpallet.motion.grid import DEFAULT_SAMPLES
from jaxpallet.spec import Invalid, Rule, Whole, check_value, field

N_CONSTRAINTS = 6
"""Rest to rest: position, velocity and acceleration at both ends."""
N_ZERO_JERK = 8
"""... and zero jerk at both ends."""
DENSE_BYTES_PER_ORDER = 160_000
"""Bytes per unit of M that the largest allocation of a run needs at its peak, estimated
from its size: the feasibility check's dense grid, ``dense_factor`` 8 x 8 M samples for
M >= 125, at about 2.5 kB a sample through the dynamics (64 x 2.5 kB = 160 kB per unit of
M). :func:`order_memory` adds the synthesis basis (N x 2 (M + 1) float64) of a matrix
product up to M = 800 (:data:`~jaxpallet.motion.synthesis.FFT_ABOVE_M`). An estimate, not
a measurement: it is meant to refuse an order that cannot fit (M = 10⁶: 150 GiB) before
anything is allocated, not to find the exact largest one."""


def order_memory(M: int) -> float:
    """Bytes a run of order M needs at its peak, about (see :data:`DENSE_BYTES_PER_ORDER`)."""
    basis = 8.0 * samples_for_order(M) * 2 * (M + 1) if M <= 800 else 0.0
    return DENSE_BYTES_PER_ORDER * M + basis


def memory_available() -> float:
    """Bytes of memory available to a new computation (``MemAvailable`` of /proc/meminfo;
    the physical memory where that cannot be read)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return float("inf")


def max_order(available: float | None = None) -> int:
    """The largest truncation order this machine's available memory allows (by
    :func:`order_memory`)."""
    available = memory_available() if available is None else available
    return max(3, int(available // DENSE_BYTES_PER_ORDER))


@dataclasses.dataclass(frozen=True)
class Order(Rule):
    """A truncation order M: a whole number >= ``min`` (six constraints need 2M + 1 > 6
    coefficients) that this machine's memory allows (checked before anything is
    allocated: M = 10⁶ would need about 150 GiB)."""

    min: int = 3

    def __call__(self, value: Any) -> int:
        M = Whole(min=self.min)(value)
        need, have = order_memory(M), memory_available()
        if need > have:
            limit = max_order(have)
            raise Invalid(
                f"needs about {need / 2**30:.3g} GiB of memory at its peak; the {have / 2**30:.3g} GiB available here allow M <= {limit}"
            )
        return M


ORDER = Order()
"""The rule for a truncation order M (:class:`Order`)."""


def check_order(M: Any, zero_jerk: bool = False) -> int:
    """M checked by :data:`ORDER` (>= 4 with zero boundary jerk), as ``trajectory.M``."""
    return check_value("trajectory.M", M, Order(min=4) if zero_jerk else ORDER)


def n_constraints(zero_jerk: bool = False) -> int:
    """Linear constraints per joint: 6, or 8 with zero jerk at both ends."""
    return N_ZERO_JERK if zero_jerk else N_CONSTRAINTS


def n_free(M: int, zero_jerk: bool = False) -> int:
    """Free values per joint for order M: 2M − 5 (2M − 7 with zero jerk at both ends)."""
    return 2 * M + 1 - n_constraints(zero_jerk)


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


def constraint_matrix(M: int, scale_power: float = 2.0, zero_jerk: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """A S (6 or 8, 2M + 1) in interleaved order, rows made dimensionless, and S's diagonal."""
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
            *([-b * harmonic**3, -b * harmonic**3 * sgn] if zero_jerk else []),  # θ⃛(0), θ⃛(T) / ω0³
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


def along_last(v: jax.Array, like: jax.Array) -> jax.Array:
    """v (n,) shaped to broadcast along the last axis of ``like`` (no implicit rank promotion)."""
    return jnp.reshape(v, (1,) * (like.ndim - v.ndim) + v.shape)


def _wy_factor(V: jax.Array, tau: jax.Array) -> jax.Array:
    """T (C, C), upper triangular, of the compact WY form Q = H0 H1 … H_{C−1} = I − Vᵀ T V
    (LAPACK's ``larft``, forward): T_jj = τ_j, T[:j, j] = −τ_j T[:j, :j] (V[:j] v_j)."""
    k = V.shape[0]
    gram = V @ V.T
    T = jnp.zeros((k, k), V.dtype)
    for j in range(k):
        T = T.at[:j, j].set(-tau[j] * (T[:j, :j] @ gram[:j, j])).at[j, j].set(tau[j])
    return T


def _wy_update(V: jax.Array, s: jax.Array, x: jax.Array) -> jax.Array:
    """x − s V for s (..., C): C broadcast products, so that XLA fuses the update with
    what follows instead of writing a matrix product's result to memory."""
    return x - sum(s[..., j : j + 1] * along_last(V[j], x) for j in range(V.shape[0]))


def _apply_q(V: jax.Array, tau: jax.Array, x: jax.Array) -> jax.Array:
    """Q x for Q = H0 H1 … H5, x (..., L): x − ((x Vᵀ) Tᵀ) V in the compact WY form (one
    pass over x for the C projections and one for the update, instead of C of each)."""
    return _wy_update(V, (x @ V.T) @ _wy_factor(V, tau).T, x)


def _apply_qt(V: jax.Array, tau: jax.Array, x: jax.Array) -> jax.Array:
    """Qᵀ x, x (..., L): x − ((x Vᵀ) T) V."""
    return _wy_update(V, (x @ V.T) @ _wy_factor(V, tau), x)


@pytree_dataclass
class FourierFamily:
    """The rest-to-rest Fourier family of order M inside a bucket of order M_b.

    Leaves (all float64, shapes from M_b, so one compilation serves a whole bucket):
      reflectors (C, L), tau (C,): Q as Householder reflectors, L = 2 M_b + 1, C the
        constraints per joint (6, or 8 with zero jerk at both ends);
      particular (2, L): c̃_p = particular[0] θ0 + particular[1] θf;
      scale (L,): S; harmonic (L,): n per position; is_cos (L,): 1 for a_n, 0 for b_n;
      free_mask (K,): 1 for the 2M + 1 − C free values in use, K = 2 M_b + 1 − C;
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
    zero_jerk: bool = field(static=True, default=False)

    @property
    def omega0(self) -> jax.Array:
        """ω0 = π / T, rad/s."""
        return jnp.pi / self.duration

    @property
    def n_constraints(self) -> int:
        """Linear constraints per joint (6, or 8 with zero jerk at both ends)."""
        return n_constraints(self.zero_jerk)

    @property
    def dim_per_joint(self) -> int:
        """Decision values per joint in the bucket, 2 M_b + 1 − C."""
        return n_free(self.bucket, self.zero_jerk)


def make_family(M: int, duration: float, bucket: int | None = None, scale_power: float = 2.0, zero_jerk: bool = False) -> FourierFamily:
    """Build the family of order ``M`` (≥ 3, ≥ 4 with ``zero_jerk``) for duration T,
    padded to ``bucket`` ≥ M."""
    M = check_order(M, zero_jerk)
    Mb = M if bucket is None else int(bucket)
    if Mb < M:
        raise ConfigError(f"bucket {Mb} is smaller than trajectory.M = {M}")
    if not np.isfinite(duration) or duration <= 0:
        raise ConfigError(f"task.duration = {duration} s must be > 0")
    nc = n_constraints(zero_jerk)
    AS, _scale = constraint_matrix(M, scale_power, zero_jerk)
    V, tau, R = _householder_qr(AS.T)
    L, Lb = 2 * M + 1, 2 * Mb + 1
    # Minimum-norm particular solutions for unit θ0 and unit θf: c̃ = Q_C R^-ᵀ b.
    y = np.linalg.solve(R.T, np.eye(nc)[:, :2])  # (C, 2)
    Q6 = np.eye(nc, L)  # rows Q e_j, j < C, by the reflectors (NumPy: setup code)
    for j in reversed(range(nc)):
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
        free_mask=jnp.asarray((np.arange(n_free(Mb, zero_jerk)) < n_free(M, zero_jerk)).astype(float)),
        order=jnp.asarray(float(M)),
        duration=jnp.asarray(float(duration)),
        bucket=Mb,
        scale_power=float(scale_power),
        zero_jerk=bool(zero_jerk),
    )


def scaled_coefficients(family: FourierFamily, z: jax.Array, q0: jax.Array, qf: jax.Array) -> jax.Array:
    """c̃ = c̃_p + Q [0; z]: (J, L) scaled coefficients from z (J, K) and θ0, θf (J,)."""
    z = z * along_last(family.free_mask, z)
    x = jnp.concatenate([jnp.zeros((*z.shape[:-1], family.n_constraints), z.dtype), z], axis=-1)
    x = _apply_q(family.reflectors, family.tau, x)
    return _particular_added(family, x, q0, qf, 1.0)


def _particular_added(family: FourierFamily, x: jax.Array, q0: jax.Array, qf: jax.Array, sign: float) -> jax.Array:
    """x ± c̃_p(θ0, θf), x (J, L), θ0 and θf (J,)."""
    p0, pf = along_last(family.particular[0], x), along_last(family.particular[1], x)
    return x + sign * (q0[..., None] * p0 + qf[..., None] * pf)


def coefficients(family: FourierFamily, z: jax.Array, q0: jax.Array, qf: jax.Array) -> jax.Array:
    """Physical coefficients c = S c̃, (J, L) interleaved [a0, a1, b1, a2, b2, …]."""
    ct = scaled_coefficients(family, z, q0, qf)
    return ct * along_last(family.scale, ct)


def decision_from_coefficients(family: FourierFamily, c: jax.Array, q0: jax.Array, qf: jax.Array) -> jax.Array:
    """The z (J, K) whose motion has coefficients c (J, L), if c meets the constraints.

    Exact for any c in the family (e.g. a lower order's optimum padded with zeros): c̃ − c̃_p
    lies in the null space, whose orthonormal basis is Q's last columns.
    """
    ct = _particular_added(family, c / along_last(family.scale, c), q0, qf, -1.0)
    z = _apply_qt(family.reflectors, family.tau, ct)[..., family.n_constraints :]
    return z * along_last(family.free_mask, z)


@jax.jit
def embed(small: FourierFamily, large: FourierFamily, z: jax.Array, q0: jax.Array, qf: jax.Array) -> jax.Array:
    """Carry z from a family of lower order into a larger one: the same motion, exactly.

    Compiled once per pair of shapes: pad the small family to the large one's bucket
    (``make_family(M_small, T, bucket=large.bucket)``, z padded with zeros) and one
    program serves every pair of orders of a bucket."""
    c = coefficients(small, z, q0, qf)
    Lb = large.scale.shape[0]
    c = c[..., :Lb] if c.shape[-1] >= Lb else jnp.concatenate([c, jnp.zeros((*c.shape[:-1], Lb - c.shape[-1]))], axis=-1)
    return decision_from_coefficients(large, c, q0, qf)


FIT_SAMPLES_PER_VALUE = 4
"""The fit of :func:`truncate` matches accelerations at this many midpoints per coefficient of
the higher family (8 a period of its top harmonic on [0, T])."""
FIT_RIDGE = 1e-12
"""The fit's pull towards the cut coefficients, relative to the mean diagonal of its normal
matrix: the directions that barely move the motion on [0, T] stay where cutting the
coefficients puts them, instead of growing without bound."""


def _acceleration_basis(family: FourierFamily, t: jax.Array) -> jax.Array:
    """d²/dt² of every interleaved basis function at times ``t``, (N, L): −(nω0)² cos nω0t
    for a_n, −(nω0)² sin nω0t for b_n, 0 for a0 (padded positions n > M give columns the
    coefficients, zero there, never use)."""
    w = family.harmonic * family.omega0
    x = t[:, None] * w[None, :]
    return -(w**2)[None, :] * jnp.where(family.is_cos[None, :] > 0.5, jnp.cos(x), jnp.sin(x))


@jax.jit
def truncate(large: FourierFamily, small: FourierFamily, z: jax.Array, q0: jax.Array, qf: jax.Array) -> jax.Array:
    """Carry z from a family of higher order into a lower one: the lower-order motion
    whose acceleration is closest, in least squares over [0, T], to the higher one's.

    With ω0 = π / T the cos and sin terms each span the functions on [0, T] alone, so a
    family is overcomplete there: an optimum of high order often holds large harmonics that
    cancel on [0, T] (they shape only the unused half period). Cutting the coefficients at
    the lower order and projecting them back onto its constraints breaks that
    cancellation (an M = 50 answer of the sweep, 806.8 J, cut to 49: 14 471 J); fitting the
    motion on [0, T] instead keeps it (807.0 J, and the order below's refinement starts
    from there). The lower family's constraints hold exactly (its decision vector is
    fitted); the directions that barely move the motion on [0, T] are held near the cut
    coefficients (:data:`FIT_RIDGE`), so the answer's coefficients stay as large as the
    higher one's.
    Compiled once per pair of families' shapes (buckets)."""
    L = large.scale.shape[0]
    n = FIT_SAMPLES_PER_VALUE * L
    t = (jnp.arange(n) + 0.5) * (large.duration / n)
    target = coefficients(large, z, q0, qf) @ _acceleration_basis(large, t).T  # (J, N)
    G = _acceleration_basis(small, t) * small.scale[None, :]  # on scaled coefficients
    K = small.dim_per_joint
    null = _apply_q(small.reflectors, small.tau, jnp.concatenate([jnp.zeros((K, small.n_constraints)), jnp.eye(K)], axis=1))
    A = (G @ null.T) * small.free_mask[None, :]  # (N, K): acceleration per unit of each free value
    zero = jnp.zeros((*z.shape[:-1], K), z.dtype)
    b = target - scaled_coefficients(small, zero, q0, qf) @ G.T  # what the particular part leaves
    cut = embed(large, small, z, q0, qf)  # the coefficients cut at the lower order, projected
    root = jnp.sqrt(FIT_RIDGE * jnp.sum(A**2) / K)  # √μ, μ relative to the mean diagonal of AᵀA
    stacked = jnp.concatenate([A, root * jnp.eye(K)], axis=0)
    fitted = jnp.linalg.lstsq(stacked, jnp.concatenate([b, root * cut], axis=-1).T)[0].T
    return fitted * along_last(small.free_mask, fitted)


@jax.jit
def reverse(family: FourierFamily, z: jax.Array, q0: jax.Array, qf: jax.Array) -> jax.Array:
    """The decision vector of the same motion run backwards, θ'(t) = θ(T − t): the move
    from ``qf`` to ``q0`` (a start for the return of a move already solved).

    cos nω0(T − t) = (−1)^n cos nω0t and sin nω0(T − t) = −(−1)^n sin nω0t, so a_n becomes
    (−1)^n a_n and b_n becomes −(−1)^n b_n; the rest-to-rest constraints hold for the
    swapped ends, so the result is exact."""
    c = coefficients(family, z, q0, qf)
    sign = (-1.0) ** family.harmonic
    flip = jnp.where(family.is_cos > 0.5, sign, -sign)
    return decision_from_coefficients(family, c * along_last(flip, c), qf, q0)
