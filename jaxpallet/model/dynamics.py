"""Rigid-body dynamics by the Lagrangian (eq 1, 37, 49; docs/reference/model.md §2).

The bodies move in the arm plane, which turns with the waist angle θ1. A body with centre
of mass (r, z) in that plane and in-plane angle φ has kinetic energy
``½ m (ṙ² + ż² + r² θ̇1²) + ½ I⊥ (θ̇1² cos² φ + φ̇²)`` (slender rod, I⊥ = m L²/12), a point
mass only the first term, the turret ``½ I_zz θ̇1²``. Potential energy is ``Σ m g z``.

Every body's centre in the plane is linear in (cos θ2, sin θ2) and (cos θ3, sin θ3):
``(r, z) = (r0 + k2 cos θ2 + k3 cos θ3, z0 + k2 sin θ2 + k3 sin θ3)`` (:func:`body_terms`).
So the kinetic energy is ``T = ½ q̇ᵀ H(θ2, θ3) q̇`` with

    H11 = I_zz + Σ m r² + Σ_rods I⊥ cos² φ,     H12 = H13 = 0,
    H22 = Σ m k2² + Σ_rods on θ2 I⊥,  H33 = Σ m k3² + Σ_rods on θ3 I⊥,
    H23 = C cos(θ2 − θ3),  C = Σ m k2 k3,

and the Euler-Lagrange equations ``τ = d/dt(∂L/∂q̇) − ∂L/∂q`` of L = T − V read
(:func:`rigid_torques`; the paper's ``H q̈ + C + G`` by Kane's method, eq 1)

    τ1 = H11 θ̈1 + (∂H11/∂θ2 θ̇2 + ∂H11/∂θ3 θ̇3) θ̇1
    τ2 = H22 θ̈2 + H23 θ̈3 − ½ ∂H11/∂θ2 θ̇1² + ∂H23/∂θ3 θ̇3² + ∂V/∂θ2
    τ3 = H23 θ̈2 + H33 θ̈3 − ½ ∂H11/∂θ3 θ̇1² + ∂H23/∂θ2 θ̇2² + ∂V/∂θ3.

These are the same numbers as differentiating L with JAX autodiff (``jax.grad`` of
:func:`lagrangian`, then a ``jax.jvp`` along (q̇, q̈); the tests check it to rounding, and
against the independent NumPy model by Kane's method), in about a fifth of the
operations: the evaluator's program is that much smaller to compile and to run.
:func:`mass_matrix` gives H(q) as the Hessian of :func:`kinetic_energy` in q̇ (autodiff).

Functions here are written for one sample of joints 1-3 (the wrist carries no energy,
§2.3). The core (:func:`rigid_torques`, :func:`torque_terms`) takes and returns
:data:`Joints`, one scalar per joint; :func:`joint_torques` and :func:`rigid_body_torques`
take and return (3,) arrays. The public wrappers in :mod:`jaxpallet` broadcast. Bodies and
joints are handled one scalar at a time (no small stacked axes), so that under ``vmap`` the
sample axis is the only array axis and XLA fuses the model into a few loops.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from jaxpallet.model.friction import friction_torques, moving_joints
from jaxpallet.model.joints import Joints, as_joints, stack_joints
from jaxpallet.model.robot import Robot
from jaxpallet.model.spring import spring_torques


@dataclasses.dataclass(frozen=True)
class BodyTerm:
    """A body as the dynamics sees it: its mass (kg), its centre in the arm plane
    ``(r0 + k2 cos θ2 + k3 cos θ3, z0 + k2 sin θ2 + k3 sin θ3)`` (m), and for a slender
    rod its in-plane angle (``2``: θ2, ``3``: θ3; None for a point mass) and length (m)."""

    mass: jax.Array
    r0: jax.Array
    z0: jax.Array
    k2: jax.Array
    k3: jax.Array
    rod: int | None = None
    length: jax.Array | float = 0.0

    def centre(self, c2, s2, c3, s3) -> tuple[jax.Array, jax.Array]:
        return self.r0 + self.k2 * c2 + self.k3 * c3, self.z0 + self.k2 * s2 + self.k3 * s3

    @property
    def inertia(self) -> jax.Array:
        """I⊥ = m L² / 12 about the centre (0 for a point mass)."""
        return self.mass * self.length**2 / 12.0 if self.rod is not None else 0.0


def body_terms(robot: Robot, payload: jax.Array) -> tuple[BodyTerm, ...]:
    """The moving bodies of docs/reference/model.md §2 (Table 8): big arm S → E, forearm E → W, drive arm
    S → D (D = S + l_d (cos θ3, sin θ3), where the balancing weight sits), driving link
    D → D + (E − S), the end effector with the payload at the tool point, the balancing
    weight at D. The attitude-hold links carry no mass in the paper and are left out."""
    b, g = robot.bodies, robot.geometry
    a, h, L2, L3, ld = g.shoulder_radius, g.shoulder_height, g.big_arm_length, g.forearm_length, g.drive_arm_length
    return (
        BodyTerm(b.big_arm_mass, a, h, 0.5 * L2, 0.0 * L2, 2, L2),
        BodyTerm(b.forearm_mass, a, h, L2, -0.5 * L3, 3, L3),
        BodyTerm(b.drive_arm_mass, a, h, 0.0 * L2, 0.5 * ld, 3, ld),
        BodyTerm(b.driving_link_mass, a, h, 0.5 * L2, ld, 2, g.driving_link_length),
        BodyTerm(b.end_effector_mass + payload, a + g.flange_radius, h - g.flange_drop, L2, -L3),
        BodyTerm(b.balancing_weight, a, h, 0.0 * L2, ld),
    )


def _bodies(robot: Robot, theta2: jax.Array, theta3: jax.Array, payload: jax.Array):
    """The bodies in the arm plane.

    Returns:
      rods: (mass, centre of mass (r, z), in-plane angle, length) for the slender rods;
      points: (mass, position (r, z)) for the point masses.
    """
    trig = (jnp.cos(theta2), jnp.sin(theta2), jnp.cos(theta3), jnp.sin(theta3))
    angle = {2: theta2, 3: theta3}
    terms = body_terms(robot, payload)
    rods = tuple((t.mass, t.centre(*trig), angle[t.rod], t.length) for t in terms if t.rod is not None)
    points = tuple((t.mass, t.centre(*trig)) for t in terms if t.rod is None)
    return rods, points


def kinetic_energy(robot: Robot, q: jax.Array | Joints, qd: jax.Array | Joints, payload: jax.Array | float = 0.0) -> jax.Array:
    """Kinetic energy T(q, q̇) of the arm, J.

    Args:
      q, qd: joint angles (rad) and speeds (rad/s) of joints 1-3, (3,) arrays or Joints.
      payload: point mass carried at the tool point, kg (0 in the paper's no-load runs).
    """
    (_, t2, t3), (w1, w2, w3) = as_joints(q), as_joints(qd)
    payload = jnp.asarray(payload, dtype=jnp.result_type(t2))

    def configuration(theta2, theta3):
        rods, points = _bodies(robot, theta2, theta3, payload)
        return [x for _, x, _, _ in rods] + [x for _, x in points], [a for _, _, a, _ in rods]

    (pos, angles), (vel, angle_rates) = jax.jvp(configuration, (t2, t3), (w2, w3))
    rods, points = _bodies(robot, t2, t3, payload)
    masses = [m for m, _, _, _ in rods] + [m for m, _ in points]
    kinetic = 0.5 * robot.bodies.turret_izz * w1**2
    for m, (r, _), (vr, vz) in zip(masses, pos, vel, strict=True):
        kinetic = kinetic + 0.5 * m * (vr**2 + vz**2 + (r * w1) ** 2)
    for (m, _, _, length), angle, rate in zip(rods, angles, angle_rates, strict=True):
        kinetic = kinetic + 0.5 * (m * length**2 / 12.0) * ((w1 * jnp.cos(angle)) ** 2 + rate**2)
    return kinetic


def potential_energy_single(robot: Robot, q: jax.Array | Joints, payload: jax.Array | float = 0.0) -> jax.Array:
    """Gravitational potential energy V(q) = Σ m g z, J (the turret's is constant: left out)."""
    _, t2, t3 = as_joints(q)
    rods, points = _bodies(robot, t2, t3, jnp.asarray(payload, dtype=jnp.result_type(t2)))
    return robot.gravity * sum(m * x[1] for m, x, _, _ in rods) + robot.gravity * sum(m * x[1] for m, x in points)


def lagrangian(robot: Robot, q: jax.Array | Joints, qd: jax.Array | Joints, payload: jax.Array | float = 0.0) -> jax.Array:
    """L = T − V, J."""
    return kinetic_energy(robot, q, qd, payload) - potential_energy_single(robot, q, payload)


def mass_matrix(robot: Robot, q: jax.Array, payload: jax.Array | float = 0.0) -> jax.Array:
    """H(q): (3, 3) joint-space inertia matrix, kg·m² (eq 1), the q̇-Hessian of T."""
    return jax.hessian(kinetic_energy, argnums=2)(robot, q, jnp.zeros_like(q), payload)


def rigid_torques(robot: Robot, q: Joints, qd: Joints, qdd: Joints, payload: jax.Array | float = 0.0) -> Joints:
    """τ = H(q) q̈ + C(q, q̇) + G(q) of one sample, as Joints of scalars, N·m (eq 1): the
    Euler-Lagrange equations of :func:`lagrangian` in the closed form of the module's
    docstring."""
    (_, t2, t3), (w1, w2, w3), (a1, a2, a3) = q, qd, qdd
    terms = body_terms(robot, jnp.asarray(payload, dtype=jnp.result_type(t2)))
    c2, s2, c3, s3 = jnp.cos(t2), jnp.sin(t2), jnp.cos(t3), jnp.sin(t3)
    g = robot.gravity
    h11, dh11_2, dh11_3 = robot.bodies.turret_izz, 0.0, 0.0
    h22 = h33 = coupling = dv2 = dv3 = 0.0
    for t in terms:
        r, _ = t.centre(c2, s2, c3, s3)
        h11 = h11 + t.mass * r * r
        dh11_2 = dh11_2 - 2.0 * t.mass * r * t.k2 * s2
        dh11_3 = dh11_3 - 2.0 * t.mass * r * t.k3 * s3
        h22, h33, coupling = h22 + t.mass * t.k2**2, h33 + t.mass * t.k3**2, coupling + t.mass * t.k2 * t.k3
        dv2, dv3 = dv2 + g * t.mass * t.k2 * c2, dv3 + g * t.mass * t.k3 * c3
        if t.rod is not None:  # I⊥ (θ̇1² cos² φ + φ̇²) / 2
            c, s_ = (c2, s2) if t.rod == 2 else (c3, s3)
            h11 = h11 + t.inertia * c * c
            if t.rod == 2:
                h22, dh11_2 = h22 + t.inertia, dh11_2 - 2.0 * t.inertia * c * s_
            else:
                h33, dh11_3 = h33 + t.inertia, dh11_3 - 2.0 * t.inertia * c * s_
    # cos(θ2 − θ3), sin(θ2 − θ3) from the sines and cosines already at hand (two transcendentals fewer a sample)
    h23, dh23_3 = coupling * (c2 * c3 + s2 * s3), coupling * (s2 * c3 - c2 * s3)  # ∂H23/∂θ2 = −∂H23/∂θ3
    return (
        h11 * a1 + (dh11_2 * w2 + dh11_3 * w3) * w1,
        h22 * a2 + h23 * a3 - 0.5 * dh11_2 * w1 * w1 + dh23_3 * w3 * w3 + dv2,
        h23 * a2 + h33 * a3 - 0.5 * dh11_3 * w1 * w1 - dh23_3 * w2 * w2 + dv3,
    )


def rigid_body_torques(robot: Robot, q: jax.Array, qd: jax.Array, qdd: jax.Array, payload: jax.Array | float = 0.0) -> jax.Array:
    """τ = H(q) q̈ + C(q, q̇) + G(q): (3,) rigid-body driving torques, N·m (eq 1); see
    :func:`rigid_torques`."""
    return stack_joints(rigid_torques(robot, as_joints(q), as_joints(qd), as_joints(qdd), payload))


def torque_terms(
    robot: Robot,
    q: Joints,
    qd: Joints,
    qdd: Joints,
    *,
    friction: bool = True,
    spring: bool = True,
    payload: jax.Array | float = 0.0,
    sign_width: jax.Array | float | None = None,
    moving: jax.Array | None = None,
) -> dict[str, Joints]:
    """:func:`joint_torques` of one sample as Joints of scalars (the evaluator's form)."""
    rigid = rigid_torques(robot, q, qd, qdd, payload)
    zero = tuple(jnp.zeros_like(r) for r in rigid)
    fric = friction_torques(robot, qd, sign_width, moving) if friction else zero
    spr = spring_torques(robot, q[1]) if spring else zero
    total = tuple(a + b + c for a, b, c in zip(rigid, fric, spr, strict=True))
    return {"rigid": rigid, "friction": fric, "spring": spr, "total": total}


def joint_torques(
    robot: Robot,
    q: jax.Array,
    qd: jax.Array,
    qdd: jax.Array,
    *,
    friction: bool = True,
    spring: bool = True,
    payload: jax.Array | float = 0.0,
    sign_width: jax.Array | float | None = None,
    moving: jax.Array | None = None,
) -> dict[str, jax.Array]:
    """The multifactor driving torques of joints 1-3 and their parts, each (3,) N·m.

    ``total = rigid + friction + spring`` (eq 37, 49), where ``friction`` is F_S (eq 36)
    and ``spring`` is −M_T on the shoulder. ``sign_width`` smooths sgn in the friction law
    (motor-shaft rad/s), for gradient-based search only; ``moving`` (3,) masks the friction
    of joints that hold still through the motion (:func:`jaxpallet.model.friction.moving_joints`).
    """
    parts = torque_terms(
        robot, as_joints(q), as_joints(qd), as_joints(qdd), friction=friction, spring=spring, payload=payload,
        sign_width=sign_width, moving=moving,
    )  # fmt: skip
    return {k: stack_joints(v) for k, v in parts.items()}


def sampled_torques(robot: Robot, q: jax.Array, qd: jax.Array, qdd: jax.Array, payload: jax.Array | float = 0.0) -> jax.Array:
    """The driving torques (N, 3) N·m of a sampled motion (q, q̇, q̈ of joints 1-3, (N, 3)
    each), the friction of joints that hold still through it masked
    (:func:`jaxpallet.model.friction.moving_joints`)."""
    moving = moving_joints(qd)
    return jax.vmap(lambda a, b, c: joint_torques(robot, a, b, c, payload=payload, moving=moving)["total"])(q, qd, qdd)
