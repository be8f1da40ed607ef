"""The public, batched dynamics API: inverse dynamics, potential energy, mass matrix.

Every function here broadcasts over leading axes and is jit-compiled (one compilation per
input shape). The model code is written for one sample and vectorised here with
``jnp.vectorize``, as brax and MJX do. (``power`` and ``energy`` broadcast over motions
in :mod:`jaxpallet.model.energy`.)
"""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp

from jaxpallet.model import dynamics
from jaxpallet.model.robot import Robot


@partial(jax.jit, static_argnames=("friction", "spring"))
def inverse_dynamics(
    robot: Robot,
    q: jax.Array,
    qd: jax.Array,
    qdd: jax.Array,
    friction: bool = True,
    spring: bool = True,
    payload: jax.Array | float = 0.0,
) -> jax.Array:
    """Joint-side driving torques of joints 1-3, N·m (eq 1, 37, 49).

    τ = H(q) q̈ + C(q, q̇) + G(q), plus F_S(q̇) with ``friction``, minus M_T(θ2) on the shoulder with ``spring``.

    Args:
      q, qd, qdd: (..., 3) joint angles (rad), speeds (rad/s), accelerations (rad/s²) of
        joints 1-3.
      friction: add the Stribeck joint friction F_S (eq 36).
      spring: add the shoulder's balance spring (eq 49).
      payload: mass at the tool point, kg.

    Returns:
      (..., 3) torques, N·m.
    """

    def one(q1, qd1, qdd1):
        return dynamics.joint_torques(robot, q1, qd1, qdd1, friction=friction, spring=spring, payload=payload)["total"]

    return jnp.vectorize(one, signature="(3),(3),(3)->(3)")(jnp.asarray(q), jnp.asarray(qd), jnp.asarray(qdd))


@jax.jit
def potential_energy(robot: Robot, q: jax.Array, payload: jax.Array | float = 0.0) -> jax.Array:
    """Gravitational potential energy of the arm, J (no spring), q of shape (..., 3)."""
    return jnp.vectorize(lambda q1: dynamics.potential_energy_single(robot, q1, payload), signature="(3)->()")(jnp.asarray(q))


@jax.jit
def mass_matrix(robot: Robot, q: jax.Array, payload: jax.Array | float = 0.0) -> jax.Array:
    """Joint-space inertia matrix H(q), (..., 3, 3) kg·m², q of shape (..., 3)."""
    return jnp.vectorize(lambda q1: dynamics.mass_matrix(robot, q1, payload), signature="(3)->(3,3)")(jnp.asarray(q))
