"""Polynomial rest-to-rest laws: the 3-4-5 law (eq 59).

θ(t) = θ0 + Δ p(s), s = t/T, with p(0) = 0, p(1) = 1 and zero velocity and acceleration
at both ends.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from jaxpallet.motion.sampled import Motion


def poly345_profile(s: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
    """The 3-4-5 profile p(s) = 10s³ − 15s⁴ + 6s⁵ and its first three s-derivatives."""
    return (
        s**3 * (10.0 + s * (-15.0 + 6.0 * s)),
        30.0 * s**2 * (1.0 - s) ** 2,
        60.0 * s * (1.0 - s) * (1.0 - 2.0 * s),
        60.0 * (1.0 - 6.0 * s + 6.0 * s**2),
    )


def poly345(q0: jax.Array, qf: jax.Array, duration: jax.Array | float, t: jax.Array) -> Motion:
    """The 3-4-5 law θ(t) = θ0 + Δ (10s³ − 15s⁴ + 6s⁵), s = t/T (eq 59).

    Rest to rest: zero velocity and acceleration at t = 0 and t = T.

    Args:
      q0, qf: (J,) joint angles at the start and end, rad.
      duration: T, s.
      t: (N,) times from the start, s.

    Returns:
      :class:`Motion` with fields (N, J).
    """
    s = (jnp.asarray(t) / duration)[:, None]
    p, dp, ddp, dddp = poly345_profile(s)
    q0, delta = q0[None, :], (qf - q0)[None, :]
    return Motion(q=q0 + delta * p, qd=delta * dp / duration, qdd=delta * ddp / duration**2, jerk=delta * dddp / duration**3)


def poly345_coefficients(q0: jax.Array, qf: jax.Array, duration: jax.Array | float) -> jax.Array:
    """Coefficients of t⁰ … t⁵ of the 3-4-5 law, (J, 6): eq 59 prints t⁰, t³, t⁴, t⁵."""
    delta = qf - q0
    T = jnp.asarray(duration)
    zeros = jnp.zeros_like(delta)
    return jnp.stack([q0, zeros, zeros, 10.0 * delta / T**3, -15.0 * delta / T**4, 6.0 * delta / T**5], axis=-1)
