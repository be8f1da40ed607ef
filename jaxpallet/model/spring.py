"""The shoulder's balance spring cylinder (eq 38-48, Table 5, docs/reference/model.md §4).

The cylinder runs from A on the waist bracket, a distance d above the shoulder axis, to
B on the big arm, a distance l from the shoulder axis. With ϕ = π/2 − θ2 the big arm's
angle from the vertical:

    L_AB = sqrt(d² + l² − 2 d l cos ϕ)          (eq 44)
    ΔX   = L_AB − (l − d)                       (eq 45)
    F    = F0 + K ΔX                            (eq 46)
    l_f  = l d sin ϕ / L_AB                     (eq 47)
    M_T  = F l_f                                (eq 48)

M_T holds the arm up, so it is subtracted from the shoulder's driving torque (eq 49).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from jaxpallet.model.joints import Joints
from jaxpallet.model.robot import Robot


def spring_torque(robot: Robot, theta2: jax.Array) -> jax.Array:
    """Balance torque M_T of the spring about the shoulder axis, N·m (eq 48).

    Args:
      theta2: big-arm elevation above the horizontal, rad (any shape).
    """
    s = robot.spring
    d, arm = s.base_distance, s.arm_distance
    cos_phi, sin_phi = jnp.sin(theta2), jnp.cos(theta2)  # ϕ = π/2 − θ2 (the same sines as the kinematics')
    length = jnp.sqrt(d**2 + arm**2 - 2.0 * d * arm * cos_phi)
    force = s.preload + s.stiffness * (length - (arm - d))
    lever = arm * d * sin_phi * (1.0 / length)
    return force * lever


def spring_torques(robot: Robot, theta2: jax.Array) -> Joints:
    """The spring's contribution to the driving torques of joints 1-3 (eq 49), N·m: (0, −M_T, 0)."""
    zero = jnp.zeros_like(theta2)
    return (zero, -spring_torque(robot, theta2), zero)
