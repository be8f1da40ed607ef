"""Joint friction through the gear reducers (Stribeck law, eq 10, 19, 22-27, 29, 35, 36).

Each shaft of a reducer has the same Stribeck law (eq 23):
``f(ω) = (Mfc + (Mfs − Mfc) exp(−(ω/ωs)²)) sgn(ω) + σ ω``, ω that shaft's speed.
Referred to the motor shaft, a joint's friction is the signed sum over its shafts,
each divided by the ratio between the motor and that shaft:

- shoulder, elbow (one stage n, eq 29/35): ``τ_f = f(n θ̇) + f(θ̇)/n``;
- waist (stages n11, n12, eq 26-27 as printed):
  ``τ_f = f(n11 n12 θ̇) + (−f(n12 θ̇) + f(θ̇)/n12)/n11``.

The per-shaft signs are ``robot.drive.stage_signs`` (the printed waist minus by default).
The joint-side friction torque is ``F_S = τ_f · n`` with the joint ratio of Table 7 (eq 36).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from jaxpallet.model.joints import Joints, as_joints, stack_joints
from jaxpallet.model.robot import Robot

REST_SPEED = 1e-9
"""A joint whose speed never exceeds this (rad/s, joint side) during a motion holds still:
its friction is that of rest, 0. A joint that holds still in a Fourier motion has speeds
of rounding size (1e-16 to 1e-11 rad/s), and sgn of those would switch its full static
friction on; any real motion of a joint reaches far higher speeds."""


def sign(x: jax.Array, width: jax.Array | float | None = None) -> jax.Array:
    """sgn(x), or ``tanh(x / width)`` when a smoothing width (same unit as x) is given; a
    width of 0 (a traced one too: one compiled program serves the smoothed and the exact
    model) is sgn(x) exactly."""
    if width is None:
        return jnp.sign(x)
    smoothed = width > 0
    return jnp.where(smoothed, jnp.tanh(x * (1.0 / jnp.where(smoothed, width, 1.0))), jnp.sign(x))


def stribeck(
    omega: jax.Array,
    coulomb: jax.Array,
    static: jax.Array,
    stribeck_velocity: jax.Array,
    viscous: jax.Array,
    width: jax.Array | float | None = None,
) -> jax.Array:
    """Stribeck friction torque on a shaft turning at ``omega`` rad/s (eq 10), N·m.

    Per-sample values are multiplied by reciprocals of the parameters rather than divided
    by them: XLA counts a division as expensive and will not duplicate it into the fused
    loops that use it, a multiplication it does (here and in the rest of the model).

    ``static`` (Mfs) is the level at ω → 0, ``coulomb`` (Mfc) the level at speed; the
    paper's labels are swapped (docs/reference/model.md §3). ``width`` smooths sgn (rad/s).
    """
    level = coulomb + (static - coulomb) * jnp.exp(-jnp.square(omega * (1.0 / stribeck_velocity)))
    return level * sign(omega, width) + viscous * omega


def shafts(stages: jax.Array) -> list[tuple[jax.Array, jax.Array]]:
    """(speed ratio, referral factor) of each shaft of a reducer, motor shaft first.

    For stages (n1, …, nk) from the motor side: shaft i turns at n_{i+1}·…·nk times the
    joint speed, and its torque reaches the motor divided by n1·…·ni.
    """
    k = stages.shape[0]
    out = []
    for i in range(k + 1):
        speed = jnp.prod(stages[i:]) if i < k else jnp.ones((), stages.dtype)
        referral = 1.0 / jnp.prod(stages[:i]) if i > 0 else jnp.ones((), stages.dtype)
        out.append((speed, referral))
    return out


def reducer_friction(
    stages: jax.Array,
    signs: jax.Array,
    params: tuple[jax.Array, jax.Array, jax.Array, jax.Array],
    joint_speed: jax.Array,
    width: jax.Array | float | None = None,
) -> jax.Array:
    """Friction of one joint's reducer referred to its motor shaft: Σ_i s_i f(ω_i) / G_i.

    Args:
      stages: (k,) stage ratios from the motor side; signs: (k + 1,) one per shaft.
      params: (Mfc, Mfs, ωs, σ) of eq 23, shared by every shaft.
      joint_speed: θ̇, rad/s (any shape).
      width: optional sgn smoothing width on the motor shaft, rad/s (the lower shafts
        use it scaled by their speed ratio, so the smoothing is one shape per joint).
    """
    parts = shafts(stages)
    top_speed = parts[0][0]
    total = jnp.zeros_like(joint_speed)
    for i, (speed, referral) in enumerate(parts):
        w = None if width is None else width * speed / top_speed
        total = total + signs[i] * referral * stribeck(speed * joint_speed, *params, w)
    return total


def motor_side_terms(robot: Robot, qd: Joints, width: jax.Array | float | None = None) -> Joints:
    """Total friction torque τ_f of each joint referred to its motor shaft, N·m (eq 26-27, 29, 35).

    Args:
      qd: joint speeds θ̇1..θ̇3, rad/s.
      width: optional sgn smoothing width on the motor shaft, rad/s.

    Returns:
      Joints of τ_f.
    """
    fr, dr = robot.friction, robot.drive
    return tuple(
        reducer_friction(
            dr.stages[j],
            dr.stage_signs[j],
            (fr.coulomb[j], fr.static[j], fr.stribeck_velocity[j], fr.viscous[j]),
            speed,
            width,
        )
        for j, speed in enumerate(qd)
    )


def friction_torques(robot: Robot, qd: Joints, width: jax.Array | float | None = None, moving: jax.Array | None = None) -> Joints:
    """Joint-side friction torque F_S = τ_f · n (eq 36) of each joint, N·m (Joints).

    ``moving`` (3,) bool, if given, says which joints move at all during the motion (see
    :data:`REST_SPEED`); a joint that holds still has no friction (exact model, ``width``
    None or 0; the smoothed one gives it none by itself).
    """
    if moving is not None:  # sgn(0) = 0: no friction at rest (tanh(ω/w) of a rounding-size ω is 0 anyway)
        keep = moving if width is None else moving | (width > 0)
        qd = tuple(jnp.where(keep[j], w, 0.0) for j, w in enumerate(qd))
    n = robot.drive.gear_ratio
    return tuple(tau * n[j] for j, tau in enumerate(motor_side_terms(robot, qd, width)))


def motor_side_friction(robot: Robot, qd: jax.Array, width: jax.Array | float | None = None) -> jax.Array:
    """:func:`motor_side_terms` of (..., 3) joint speeds, (..., 3) N·m."""
    return stack_joints(motor_side_terms(robot, as_joints(qd), width))


def joint_friction(robot: Robot, qd: jax.Array, width: jax.Array | float | None = None, moving: jax.Array | None = None) -> jax.Array:
    """:func:`friction_torques` of (..., 3) joint speeds, (..., 3) N·m."""
    return stack_joints(friction_torques(robot, as_joints(qd), width, moving))


REST_SPEED_FLOAT32 = 1e-4
"""rad/s: :data:`REST_SPEED` of a motion sampled in float32 (a population's fitness in
float32), whose rounding-size speeds reach 1e-7 rad/s; a real motion's are far above both."""


def moving_joints(qd: jax.Array, axis: int = 0) -> jax.Array:
    """(3,) bool: which joints of a sampled motion move at all; qd (N, 3), or (3, N) with
    ``axis=-1`` (the rest speed by its precision: :data:`REST_SPEED`, :data:`REST_SPEED_FLOAT32`)."""
    rest = REST_SPEED_FLOAT32 if jnp.result_type(qd) == jnp.float32 else REST_SPEED
    return jnp.max(jnp.abs(qd), axis=axis) > rest
