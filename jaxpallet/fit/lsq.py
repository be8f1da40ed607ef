"""Bounded nonlinear least squares by Levenberg-Marquardt, Jacobians by ``jax.jacfwd``.

Used to calibrate the model against the paper's figures (:mod:`jaxpallet.calibrate`) and
to identify friction from measured data (:mod:`jaxpallet.identify`). Parameters live in an
unconstrained space u; a map p(u) keeps them inside their bounds (logistic for a finite
interval, exp for p > 0), so every iterate is physical.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import jax
import jax.numpy as jnp
import numpy as np


@dataclasses.dataclass(frozen=True)
class Bound:
    """Where a parameter may lie: (lower, upper), or (lower, None) for p > lower."""

    lower: float
    upper: float | None = None

    def to_physical(self, u: jax.Array) -> jax.Array:
        if self.upper is None:
            return self.lower + jnp.exp(u)
        return self.lower + (self.upper - self.lower) * jax.nn.sigmoid(u)

    def to_unconstrained(self, p: float) -> float:
        if self.upper is None:
            return float(np.log(max(p - self.lower, 1e-300)))
        x = np.clip((p - self.lower) / (self.upper - self.lower), 1e-9, 1.0 - 1e-9)
        return float(np.log(x / (1.0 - x)))


@dataclasses.dataclass
class LSQResult:
    """p: fitted parameters; residuals at p; cost ½‖r‖²; jacobian ∂r/∂p at p;
    iterations; converged."""

    p: np.ndarray
    residuals: np.ndarray
    cost: float
    jacobian: np.ndarray
    iterations: int
    converged: bool

    def standard_errors(self, n_data: int | None = None) -> np.ndarray:
        """Standard errors of p from the Gauss-Newton covariance s² (JᵀJ)⁻¹, with
        s² = ‖r‖² / (n − k) over the first ``n_data`` residuals (the data, not priors)."""
        n = len(self.residuals) if n_data is None else n_data
        k = len(self.p)
        dof = max(n - k, 1)
        s2 = float(np.sum(self.residuals[:n] ** 2)) / dof
        J = self.jacobian
        cov = s2 * np.linalg.pinv(J.T @ J)
        return np.sqrt(np.clip(np.diag(cov), 0.0, None))


def levenberg_marquardt(
    residual_fn: Callable[[jax.Array], jax.Array],
    initial: Sequence[float],
    bounds: Sequence[Bound],
    max_iterations: int = 100,
    tolerance: float = 1e-12,
) -> LSQResult:
    """Minimise ½‖r(p)‖² over p inside ``bounds`` from ``initial``.

    The damped Gauss-Newton step (JᵀJ + λ diag JᵀJ) δ = −Jᵀr is taken in the
    unconstrained space; λ falls after a step that lowers the cost and rises after one
    that does not. Stops when the cost changes by less than ``tolerance`` relative, or
    when no step lowers it (λ > 1e12).
    """
    bounds = list(bounds)

    def physical(u):
        return jnp.stack([b.to_physical(u[i]) for i, b in enumerate(bounds)])

    res_u = lambda u: residual_fn(physical(u))
    res_and_jac = jax.jit(lambda u: (res_u(u), jax.jacfwd(res_u)(u)))
    u = jnp.array([b.to_unconstrained(p) for b, p in zip(bounds, initial, strict=True)])
    r, J = res_and_jac(u)
    cost = 0.5 * float(r @ r)
    damping, converged, iterations = 1e-3, False, 0
    while iterations < max_iterations:
        iterations += 1
        JtJ, g = J.T @ J, J.T @ r
        step = jnp.linalg.solve(JtJ + damping * (jnp.diag(jnp.diag(JtJ)) + 1e-12 * jnp.eye(len(u))), -g)
        r_new, J_new = res_and_jac(u + step)
        cost_new = 0.5 * float(r_new @ r_new)
        if np.isfinite(cost_new) and cost_new <= cost:
            done = cost - cost_new <= tolerance * max(cost, 1e-300)
            u, r, J, cost = u + step, r_new, J_new, cost_new
            damping = max(damping / 3.0, 1e-9)
            if done:
                converged = True
                break
        else:
            damping *= 4.0
            if damping > 1e12:
                converged = True  # no step lowers the cost: a (bounded) minimum
                break
    p = physical(u)
    jac_p = jax.jacfwd(residual_fn)(p)
    return LSQResult(
        p=np.asarray(p),
        residuals=np.asarray(r),
        cost=cost,
        jacobian=np.asarray(jac_p),
        iterations=iterations,
        converged=converged,
    )
