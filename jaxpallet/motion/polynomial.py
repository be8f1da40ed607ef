"""Polynomial rest-to-rest laws: the 3-4-5 law (eq 59) and the 4-5-6-7 law.

θ(t) = θ0 + Δ p(s), s = t/T, with p(0) = 0, p(1) = 1 and zero velocity and acceleration
at both ends; the 4-5-6-7 law also has zero jerk there (docs/reference/model.md §9).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from jaxpallet.motion.sampled import Motion

PEAK_JERK_345 = 60.0
"""The 3-4-5 profile's peak third derivative (at s = 0 and 1): peak jerk 60 |Δθ| / T³."""
PEAK_JERK_4567 = 52.5
"""The 4-5-6-7 profile's peak third derivative (at s = 1/2)."""


def poly345_profile(s: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
    """The 3-4-5 profile p(s) = 10s³ − 15s⁴ + 6s⁵ and its first three s-derivatives."""
    return (
        s**3 * (10.0 + s * (-15.0 + 6.0 * s)),
        30.0 * s**2 * (1.0 - s) ** 2,
        60.0 * s * (1.0 - s) * (1.0 - 2.0 * s),
        60.0 * (1.0 - 6.0 * s + 6.0 * s**2),
    )


def poly4567_profile(s: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
    """The 4-5-6-7 profile p(s) = 35s⁴ − 84s⁵ + 70s⁶ − 20s⁷ and its first three s-derivatives."""
    u = s * (1.0 - s)
    return (
        s**4 * (35.0 + s * (-84.0 + s * (70.0 - 20.0 * s))),
        140.0 * u**3,
        420.0 * u**2 * (1.0 - 2.0 * s),
        840.0 * u * (1.0 - 5.0 * s + 5.0 * s**2),
    )


PROFILES = {"poly345": poly345_profile, "poly4567": poly4567_profile}
"""The polynomial laws by name."""


def law_index(law: str) -> jax.Array:
    """A law's place among :data:`PROFILES` as an array: the ``law`` argument of
    :func:`profile` (and :func:`polynomial`, :func:`detoured`) as a traced value, so that
    one compiled program serves both laws."""
    return jnp.asarray(list(PROFILES).index(law), dtype=jnp.int32)


def profile(law: str | jax.Array, s: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
    """The profile of ``law`` (a key of :data:`PROFILES`, or its :func:`law_index`) and its
    first three s-derivatives at s."""
    if isinstance(law, str):
        return PROFILES[law](s)
    return jax.lax.switch(law, list(PROFILES.values()), s)


def polynomial(law: str | jax.Array, q0: jax.Array, qf: jax.Array, duration: jax.Array | float, t: jax.Array) -> Motion:
    """The polynomial law ``law`` (a key of :data:`PROFILES`, or its :func:`law_index`): θ(t) = θ0 + Δ p(t/T).

    Args:
      q0, qf: (J,) joint angles at the start and end, rad.
      duration: T, s.
      t: (N,) times from the start, s.

    Returns:
      :class:`Motion` with fields (N, J).
    """
    s = (jnp.asarray(t) / duration)[:, None]
    p, dp, ddp, dddp = profile(law, s)
    q0, delta = q0[None, :], (qf - q0)[None, :]
    return Motion(q=q0 + delta * p, qd=delta * dp / duration, qdd=delta * ddp / duration**2, jerk=delta * dddp / duration**3)


def bump_profile(s: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
    """b(s) = 64 s³ (1 − s)³, 1 at s = 1/2, with zero value, slope and curvature at both ends
    (a detour added to a rest-to-rest law keeps it rest to rest), and its first three
    s-derivatives."""
    u = s * (1.0 - s)
    return (
        64.0 * u**3,
        192.0 * u**2 * (1.0 - 2.0 * s),
        384.0 * u * (1.0 - 5.0 * s + 5.0 * s**2),
        384.0 * (1.0 - 2.0 * s) * (1.0 - 10.0 * u),
    )


def detoured(law: str | jax.Array, q0: jax.Array, qf: jax.Array, duration: jax.Array | float, t: jax.Array, bump: jax.Array) -> Motion:
    """The polynomial law ``law`` plus a detour: θ(t) = θ0 + Δ p(s) + b(s) β, with the bump
    profile b (:func:`bump_profile`) and its size β (J,), rad (β = 0: the law itself). Rest
    to rest like the law; a β that lifts the tool at the middle carries it over obstacles."""
    m = polynomial(law, q0, qf, duration, t)
    s = (jnp.asarray(t) / duration)[:, None]
    b, db, ddb, dddb = bump_profile(s)
    beta = bump[None, :]
    return Motion(
        q=m.q + b * beta, qd=m.qd + db * beta / duration, qdd=m.qdd + ddb * beta / duration**2, jerk=m.jerk + dddb * beta / duration**3
    )


def poly345(q0: jax.Array, qf: jax.Array, duration: jax.Array | float, t: jax.Array) -> Motion:
    """The 3-4-5 law θ(t) = θ0 + Δ (10s³ − 15s⁴ + 6s⁵), s = t/T (eq 59): zero velocity
    and acceleration at t = 0 and t = T. q0, qf (J,), t (N,) → :class:`Motion` (N, J)."""
    return polynomial("poly345", q0, qf, duration, t)


def poly4567(q0: jax.Array, qf: jax.Array, duration: jax.Array | float, t: jax.Array) -> Motion:
    """The 4-5-6-7 law θ(t) = θ0 + Δ (35s⁴ − 84s⁵ + 70s⁶ − 20s⁷): zero velocity,
    acceleration and jerk at t = 0 and t = T. q0, qf (J,), t (N,) → :class:`Motion` (N, J)."""
    return polynomial("poly4567", q0, qf, duration, t)


def poly345_coefficients(q0: jax.Array, qf: jax.Array, duration: jax.Array | float) -> jax.Array:
    """Coefficients of t⁰ … t⁵ of the 3-4-5 law, (J, 6): eq 59 prints t⁰, t³, t⁴, t⁵."""
    delta = qf - q0
    T = jnp.asarray(duration)
    zeros = jnp.zeros_like(delta)
    return jnp.stack([q0, zeros, zeros, 10.0 * delta / T**3, -15.0 * delta / T**4, 6.0 * delta / T**5], axis=-1)


def poly4567_coefficients(q0: jax.Array, qf: jax.Array, duration: jax.Array | float) -> jax.Array:
    """Coefficients of t⁰ … t⁷ of the 4-5-6-7 law, (J, 8)."""
    delta = qf - q0
    T = jnp.asarray(duration)
    zeros = jnp.zeros_like(delta)
    high = [35.0 * delta / T**4, -84.0 * delta / T**5, 70.0 * delta / T**6, -20.0 * delta / T**7]
    return jnp.stack([q0, zeros, zeros, zeros, *high], axis=-1)
