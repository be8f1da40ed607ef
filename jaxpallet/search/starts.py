"""Where a search starts: a path (a polynomial law's, or any sampled motion) fitted into
the Fourier family, least squares, its boundary constraints exact."""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp

from jaxpallet.model.limits import LimitsSpec
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task
from jaxpallet.motion.fourier import coefficients as family_coefficients
from jaxpallet.motion.polynomial import polynomial
from jaxpallet.motion.sampled import Motion
from jaxpallet.motion.synthesis import synthesize
from jaxpallet.search.problem import Problem, carried, make_problem


@jax.jit
def fit_path(problem: Problem, target: Motion, weights: tuple[float, float, float] = (1.0, 0.0, 0.0)) -> jax.Array:
    """The decision vector whose motion best matches ``target`` on the grid, least squares.

    The motion is affine in z, so each joint is one linear least-squares problem over its
    q, q̇, q̈ misfits (weighted by ``weights``). Whatever the fit, the result meets the
    boundary constraints exactly.

    Args:
      target: the path to encode, sampled on the problem's grid, fields (N, ≥ 3).

    Returns:
      the flat decision vector (3 (2 M_b − 5),).
    """
    fam, K = problem.family, problem.family.dim_per_joint
    w = jnp.asarray(weights)[:, None]

    def channels(zj, j):  # (3, N): q, q̇, q̈ of joint j
        c = family_coefficients(fam, zj[None], problem.q0[j : j + 1], problem.qf[j : j + 1])
        q, qd, qdd, _ = synthesize(fam, problem.basis, c, problem.grid.size, problem.synthesis)
        return w * jnp.stack([q[:, 0], qd[:, 0], qdd[:, 0]])

    out = []
    for j in range(3):
        zero = jnp.zeros(K)
        A = jax.jacfwd(channels)(zero, j).reshape(-1, K)
        b = (w * jnp.stack([target.q[:, j], target.qd[:, j], target.qdd[:, j]]) - channels(zero, j)).reshape(-1)
        sol, *_ = jnp.linalg.lstsq(A, b)
        out.append(sol * fam.free_mask)
    return jnp.stack(out).reshape(-1)


FIT_ORDER = 16
"""Polynomial paths are fitted at order min(M, 16) and embedded exactly into M (see
:func:`polynomial_starts`)."""


def fit_problem(robot: Robot, task: Task, problem: Problem) -> Problem | None:
    """The problem a polynomial path of ``problem`` is fitted on: the same task at order
    :data:`FIT_ORDER` when M is higher (None: ``problem`` itself)."""
    if problem.order <= FIT_ORDER:
        return None
    zero_jerk = LimitsSpec(boundary_jerk="zero" if problem.family.zero_jerk else "free")
    return make_problem(robot, task, FIT_ORDER, limits=zero_jerk, boundary=(problem.q0, problem.qf))


@partial(jax.jit, static_argnames="laws")
def polynomial_starts(problem: Problem, small: Problem | None, laws: tuple[str, ...]) -> jax.Array:
    """Polynomial laws' paths (``poly345``, ``poly4567``) as decision vectors of ``problem``,
    (k, dim), in one program.

    Each path is the least-squares fit of the law at order min(M, :data:`FIT_ORDER`)
    (on ``small``, :func:`fit_problem`; None: on ``problem``), embedded exactly into M: the
    3-4-5 path is all but inside the family already at M = 8 (its energy to 1e-9), so
    fitting at a low order loses nothing and costs O(M) instead of O(M²N)."""
    on = problem if small is None else small
    out = []
    for law in laws:
        z = fit_path(on, polynomial(law, on.q0, on.qf, on.family.duration, on.grid.t))
        out.append(z if small is None else carried(small, z, problem))
    return jnp.stack(out)


def polynomial_start(robot: Robot, task: Task, problem: Problem, law: str = "poly345") -> jax.Array:
    """A polynomial law's path (3-4-5 or 4-5-6-7) as a decision vector of ``problem``
    (:func:`polynomial_starts`)."""
    return polynomial_starts(problem, fit_problem(robot, task, problem), (law,))[0]
