"""Motor and energy model (eq 50-58, docs/reference/model.md §5).

Per joint i, with τ_i the driving torque (rigid + friction + spring), n_i the joint
ratio, k_t the torque constant and R the winding resistance:

- motor torque τ_motor = τ_i / n_i (eq 51); current i = τ_motor / k_t (eq 52);
- mechanical power P_E = |τ_motor θ̇ n| (eq 57) — negative power counts as spent
  (no regeneration), as the paper's |·| says;
- copper loss P_R = (τ_motor / k_t)² R (eq 53);
- friction power P_f = |τ_f θ̇ n| (eq 55), τ_f the motor-side friction.

Energies over [t0, tf]: mechanical W_E (eq 58), copper, friction;
dissipation = friction + copper (eq 56); total = mechanical + copper (eq 54);
useful = total − dissipation.

Energies are integrals over a :class:`~jaxpallet.motion.grid.TimeGrid` (the midpoint rule
by default; its module says why). Samples given as a plain time array are integrated by
the trapezoid rule over those samples.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from jaxpallet._pytree import pytree_dataclass
from jaxpallet.model.dynamics import torque_terms
from jaxpallet.model.friction import moving_joints
from jaxpallet.model.joints import Joints, as_joints, stack_joints
from jaxpallet.model.robot import Robot
from jaxpallet.motion.grid import TimeGrid
from jaxpallet.records import Energy


@pytree_dataclass
class Power:
    """Power time series per joint, each (N, 3) in W.

    mechanical: |τ θ̇| (eq 57, braking counts as spent); copper: i² R (eq 53); friction:
    |τ_f θ̇ n| (eq 55); shaft: τ θ̇, signed (negative while the joint brakes), for the
    drive-level accounting of :mod:`jaxpallet.model.drive`.
    """

    mechanical: jax.Array
    copper: jax.Array
    friction: jax.Array
    shaft: jax.Array

    @property
    def dissipation(self) -> jax.Array:
        """Friction plus copper loss (eq 56), W."""
        return self.friction + self.copper

    @property
    def total(self) -> jax.Array:
        """Mechanical plus copper (eq 54), W."""
        return self.mechanical + self.copper


def smooth_abs(x: jax.Array, width: jax.Array | float | None = None) -> jax.Array:
    """|x|, or ``sqrt(x² + w²) − w`` for a smoothing width w (same unit as x); w = 0 (a
    traced 0 too) is |x| exactly."""
    if width is None:
        return jnp.abs(x)
    smoothed = width > 0
    w = jnp.where(smoothed, width, 1.0)
    return jnp.where(smoothed, jnp.sqrt(x * x + w * w) - w, jnp.abs(x))


def motor_torque(robot: Robot, tau: jax.Array) -> jax.Array:
    """τ_motor = τ / n (eq 51), N·m on the motor shaft; tau of shape (..., 3)."""
    return tau / jnp.broadcast_to(robot.drive.gear_ratio, tau.shape)


def power_terms(robot: Robot, total: Joints, friction: Joints, qd: Joints, abs_width: jax.Array | float | None = None) -> dict[str, Joints]:
    """The powers of :class:`Power` at one sample, as Joints of scalars, W, from the driving
    torques ``total`` and their friction part ``friction`` (joint side, N·m) and the speeds."""
    n, kt = robot.drive.gear_ratio, robot.drive.torque_constant
    resistance = jnp.broadcast_to(robot.drive.winding_resistance, (3,))
    shaft = tuple(t * w for t, w in zip(total, qd, strict=True))  # τ_motor θ̇ n = τ θ̇, signed
    return {
        "mechanical": tuple(smooth_abs(p, abs_width) for p in shaft),  # |τ_motor θ̇ n| = |τ θ̇|
        "copper": tuple(jnp.square(t * (1.0 / (n[j] * kt[j]))) * resistance[j] for j, t in enumerate(total)),
        "friction": tuple(smooth_abs(f * w, abs_width) for f, w in zip(friction, qd, strict=True)),  # |F_S θ̇|
        "shaft": shaft,
    }


def power_sample(
    robot: Robot,
    q: jax.Array,
    qd: jax.Array,
    qdd: jax.Array,
    *,
    payload: jax.Array | float = 0.0,
    sign_width: jax.Array | float | None = None,
    abs_width: jax.Array | float | None = None,
    moving: jax.Array | None = None,
) -> Power:
    """Mechanical, copper and friction power of joints 1-3 at one sample, each (3,) W.

    ``moving`` (3,) bool: which joints move at all during the motion (None: all).
    """
    qd = as_joints(qd)
    tau = torque_terms(robot, as_joints(q), qd, as_joints(qdd), payload=payload, sign_width=sign_width, moving=moving)
    return Power(**{k: stack_joints(v) for k, v in power_terms(robot, tau["total"], tau["friction"], qd, abs_width).items()})


def over_motions(fn, *arrays: jax.Array):
    """``fn`` of (N, 3) arrays applied to every motion of (..., N, 3) arrays (vmap over the
    leading axes; a single motion is passed straight through)."""
    lead = arrays[0].shape[:-2]
    if not lead:
        return fn(*arrays)
    out = jax.vmap(fn)(*(x.reshape(-1, *x.shape[-2:]) for x in arrays))
    return jax.tree_util.tree_map(lambda y: y.reshape(*lead, *y.shape[1:]), out)


@jax.jit
def power(
    robot: Robot,
    q: jax.Array,
    qd: jax.Array,
    qdd: jax.Array,
    *,
    payload: jax.Array | float = 0.0,
    sign_width: jax.Array | float | None = None,
    abs_width: jax.Array | float | None = None,
    moving: jax.Array | None = None,
) -> Power:
    """Power time series (eq 53, 55, 57): q, q̇, q̈ of shape (..., N, 3) (leading axes are
    motions) give fields of shape (..., N, 3), W.

    ``moving`` (3,) bool: which joints move at all (None: taken from each motion's
    samples, by :func:`~jaxpallet.model.friction.moving_joints`).
    """

    def one(q, qd, qdd):
        mask = moving_joints(qd) if moving is None else moving
        fn = lambda a, b, c: power_sample(robot, a, b, c, payload=payload, sign_width=sign_width, abs_width=abs_width, moving=mask)
        return jax.vmap(fn)(q, qd, qdd)

    return over_motions(one, *(jnp.asarray(x) for x in (q, qd, qdd)))


def energy_from_power(grid: TimeGrid, p: Power) -> Energy:
    """Integrate a :class:`Power` series over a grid into per-joint energies (3,) J."""
    mechanical, copper, friction = (grid.integrate(x) for x in (p.mechanical, p.copper, p.friction))
    dissipation = friction + copper
    total = mechanical + copper
    return Energy(
        mechanical=mechanical,
        copper=copper,
        friction=friction,
        dissipation=dissipation,
        total=total,
        useful=total - dissipation,
    )


@jax.jit
def energy(
    robot: Robot,
    t: jax.Array | TimeGrid,
    q: jax.Array,
    qd: jax.Array,
    qdd: jax.Array,
    *,
    payload: jax.Array | float = 0.0,
    sign_width: jax.Array | float | None = None,
    abs_width: jax.Array | float | None = None,
    moving: jax.Array | None = None,
) -> Energy:
    """Energy of joints 1-3 over sampled motions (eq 50-58).

    Args:
      t: (N,) sample times, s, increasing (integrated by the trapezoid rule), or a
        :class:`TimeGrid` (its own weights; ``TimeGrid.midpoint`` is the accurate choice).
      q, qd, qdd: (..., N, 3) joint angles, speeds and accelerations of joints 1-3 (a
        wrist column, (..., N, 4), is accepted and ignored); leading axes are motions.
      payload: mass carried at the tool point, kg.
      sign_width, abs_width: smoothing of sgn (motor-shaft rad/s) and |·| (W) for
        gradient-based search; leave them None for the exact model.
      moving: (3,) bool, which joints move at all (None: from the samples).

    Returns:
      :class:`Energy` with fields of shape (..., 3), J.
    """
    q, qd, qdd = (jnp.asarray(x)[..., :3] for x in (q, qd, qdd))
    grid = t if isinstance(t, TimeGrid) else TimeGrid.trapezoid(t)

    def one(q, qd, qdd):
        p = power(robot, q, qd, qdd, payload=payload, sign_width=sign_width, abs_width=abs_width, moving=moving)
        return energy_from_power(grid, p)

    return over_motions(one, q, qd, qdd)
