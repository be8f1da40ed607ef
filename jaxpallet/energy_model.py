"""Motor and energy model (eq 50-58, MODEL.md §5).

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

Quadrature. Trajectories planned here are sampled on a :class:`TimeGrid`: the midpoint
rule, N equal cells of [t0, tf] sampled at their centres. At rest (θ̇ = 0) friction is
sgn(0) = 0, but just after the start it is the static level Mfs (518 N·m joint-side on
the shoulder), so the integrands jump at both ends; a rule that samples the ends (the
trapezoid rule) then converges only at first order (2e-5 relative at N = 2001), while the
open midpoint rule stays second order: on the 3-4-5 task, N = 1000 changes no total by
more than 5e-10 relative when doubled. The integrands have kinks (|·|, sgn) wherever a
power or a speed changes sign, so higher-order rules gain nothing. Samples given as a
plain time array (the public ``energy(robot, t, ...)``) are integrated by the trapezoid
rule over those samples.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet._pytree import pytree_dataclass
from jaxpallet.dynamics import joint_torques
from jaxpallet.robot import Robot

DEFAULT_SAMPLES = 1000
"""Midpoint-rule cells over [t0, tf] for smooth (3-4-5, low-M) trajectories."""


@pytree_dataclass
class TimeGrid:
    """Sample times and quadrature weights over [t0, tf], each (N,) in s.

    Times are measured from the start of the motion. ``TimeGrid.midpoint(T, N)`` is the
    default: t_k = (k + ½) T/N, weights T/N.
    """

    t: jax.Array
    weights: jax.Array

    @classmethod
    def midpoint(cls, duration: float | jax.Array, n: int = DEFAULT_SAMPLES) -> TimeGrid:
        """N equal cells over [0, T], sampled at their centres (the midpoint rule)."""
        h = jnp.asarray(duration, dtype=jnp.float64) / n
        return cls(t=(jnp.arange(n, dtype=jnp.float64) + 0.5) * h, weights=jnp.full((n,), h))

    @classmethod
    def gauss_legendre(cls, duration: float | jax.Array, n: int) -> TimeGrid:
        """Gauss-Legendre nodes and weights on [0, T]: exact for polynomials of degree
        2n − 1, for smooth integrands only (tests of conservation laws)."""
        x, w = np.polynomial.legendre.leggauss(n)
        T = jnp.asarray(duration, dtype=jnp.float64)
        return cls(t=0.5 * T * (jnp.asarray(x) + 1.0), weights=0.5 * T * jnp.asarray(w))

    @classmethod
    def trapezoid(cls, t: jax.Array) -> TimeGrid:
        """Trapezoid weights for arbitrary increasing sample times."""
        t = jnp.asarray(t)
        dt = jnp.diff(t)
        w = 0.5 * (jnp.concatenate([dt, jnp.zeros((1,), t.dtype)]) + jnp.concatenate([jnp.zeros((1,), t.dtype), dt]))
        return cls(t=t, weights=w)

    @property
    def size(self) -> int:
        return self.t.shape[0]

    def integrate(self, y: jax.Array) -> jax.Array:
        """∫ y dt, y of shape (N, ...)."""
        return jnp.tensordot(self.weights, y, axes=(0, 0))


@pytree_dataclass
class Power:
    """Power time series per joint, each (N, 3) in W."""

    mechanical: jax.Array
    copper: jax.Array
    friction: jax.Array

    @property
    def dissipation(self) -> jax.Array:
        """Friction plus copper loss (eq 56), W."""
        return self.friction + self.copper

    @property
    def total(self) -> jax.Array:
        """Mechanical plus copper (eq 54), W."""
        return self.mechanical + self.copper


@pytree_dataclass
class Energy:
    """Energy per joint over a motion, each (3,) in J (waist, shoulder, elbow)."""

    mechanical: jax.Array
    copper: jax.Array
    friction: jax.Array
    dissipation: jax.Array
    total: jax.Array
    useful: jax.Array

    def as_dict(self) -> dict[str, list[float]]:
        """Plain lists, for JSON."""
        return {k: [float(v) for v in getattr(self, k)] for k in ENERGY_FIELDS}


ENERGY_FIELDS = ("mechanical", "copper", "friction", "dissipation", "total", "useful")


def smooth_abs(x: jax.Array, width: jax.Array | float | None = None) -> jax.Array:
    """|x|, or ``sqrt(x² + w²) − w`` for a smoothing width w (same unit as x)."""
    if width is None:
        return jnp.abs(x)
    return jnp.sqrt(x * x + width * width) - width


def motor_torque(robot: Robot, tau: jax.Array) -> jax.Array:
    """τ_motor = τ / n (eq 51), N·m on the motor shaft; tau of shape (..., 3)."""
    return tau / jnp.broadcast_to(robot.drive.gear_ratio, tau.shape)


def motor_current(robot: Robot, tau: jax.Array) -> jax.Array:
    """i = τ_motor / k_t (eq 52), A; tau of shape (..., 3)."""
    return motor_torque(robot, tau) / jnp.broadcast_to(robot.drive.torque_constant, tau.shape)


def power_sample(
    robot: Robot,
    q: jax.Array,
    qd: jax.Array,
    qdd: jax.Array,
    *,
    payload: jax.Array | float = 0.0,
    sign_width: jax.Array | float | None = None,
    abs_width: jax.Array | float | None = None,
) -> Power:
    """Mechanical, copper and friction power of joints 1-3 at one sample, each (3,) W."""
    tau = joint_torques(robot, q, qd, qdd, payload=payload, sign_width=sign_width)
    mechanical = smooth_abs(tau["total"] * qd, abs_width)  # |τ_motor θ̇ n| = |τ θ̇|
    copper = jnp.square(motor_current(robot, tau["total"])) * robot.drive.winding_resistance
    friction = smooth_abs(tau["friction"] * qd, abs_width)  # |τ_f θ̇ n| = |F_S θ̇|
    return Power(mechanical=mechanical, copper=copper, friction=friction)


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
) -> Power:
    """Power time series: q, q̇, q̈ of shape (N, 3) give fields of shape (N, 3), W."""
    fn = lambda a, b, c: power_sample(robot, a, b, c, payload=payload, sign_width=sign_width, abs_width=abs_width)
    return jax.vmap(fn)(q, qd, qdd)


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
) -> Energy:
    """Energy of joints 1-3 over a sampled motion (eq 50-58).

    Args:
      t: (N,) sample times, s, increasing (integrated by the trapezoid rule), or a
        :class:`TimeGrid` (its own weights; ``TimeGrid.midpoint`` is the accurate choice).
      q, qd, qdd: (N, 3) joint angles, speeds and accelerations of joints 1-3 (a (N, 4)
        array with the wrist is accepted; the wrist column is ignored).
      payload: mass carried at the tool point, kg.
      sign_width, abs_width: smoothing of sgn (motor-shaft rad/s) and |·| (W) for
        gradient-based search; leave them None for the exact model.

    Returns:
      :class:`Energy` with fields of shape (3,), J.
    """
    q, qd, qdd = (jnp.asarray(x)[..., :3] for x in (q, qd, qdd))
    p = power(robot, q, qd, qdd, payload=payload, sign_width=sign_width, abs_width=abs_width)
    grid = t if isinstance(t, TimeGrid) else TimeGrid.trapezoid(t)
    return energy_from_power(grid, p)
