"""Gradient refinement with optax: smoothed model, continuation to the exact one.

The energy is differentiable almost everywhere, but |P| (no regeneration, eq 57) and
sgn(θ̇) (Stribeck friction) have kinks and jumps exactly where an optimum likes to sit
(a joint that pauses, a power that touches zero). Refinement therefore minimises a
smoothed energy, sgn(ω) → tanh(ω/w_ω) and |P| → √(P² + w_P²) − w_P, in stages whose
widths shrink towards zero (continuation), each stage warm-started from the last, with
optax's L-BFGS (zoom line search) or Adam.

After every stage the *exact* (unsmoothed) energy of the iterate is computed, and the
refinement returns the decision vector with the lowest exact energy among the start and
all stages. So refinement never makes a result worse, and the energy it reports is always
the exact model's. The whole refinement is one compiled program per (spec, shapes).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from functools import lru_cache
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import optax

from jaxpallet._compile import compiled, run_timed
from jaxpallet._pytree import pytree_dataclass
from jaxpallet.configs import reject_unknown_keys
from jaxpallet.errors import ConfigError
from jaxpallet.evaluator import Problem, Smoothing, safe_fitness, total_energy


@dataclasses.dataclass(frozen=True)
class RefineSpec:
    """A continuation schedule for gradient refinement. Hashable (it keys compilation).

    Attributes:
      optimizer: ``lbfgs`` (optax L-BFGS, zoom line search) or ``adam``.
      sign_widths: sgn smoothing width per stage, motor-shaft rad/s (decreasing).
      abs_widths: |·| smoothing width per stage, W (same length).
      iterations: optimizer steps per stage (at most).
      learning_rate: Adam's step size (ignored by L-BFGS).
      tolerance: a stage ends early when the gradient norm falls below this.
    """

    optimizer: str = "lbfgs"
    sign_widths: tuple[float, ...] = (20.0, 5.0, 1.0, 0.25)
    abs_widths: tuple[float, ...] = (20.0, 5.0, 1.0, 0.25)
    iterations: int = 100
    learning_rate: float = 1e-3
    tolerance: float = 1e-6

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any]) -> RefineSpec:
        reject_unknown_keys(cls, cfg, "search.refine", "refinement setting")
        kw = dict(cfg)
        for key in ("sign_widths", "abs_widths"):
            if key in kw:
                kw[key] = tuple(float(x) for x in kw[key])
        spec = cls(**kw)
        spec.check()
        return spec

    def check(self) -> None:
        def bad(key, why):
            raise ConfigError(f"search.refine.{key} = {getattr(self, key)!r} {why}")

        if self.optimizer not in ("lbfgs", "adam"):
            bad("optimizer", "must be lbfgs or adam")
        if len(self.sign_widths) != len(self.abs_widths) or not self.sign_widths:
            bad("abs_widths", f"needs one width per stage, as sign_widths {self.sign_widths!r}")
        for key in ("sign_widths", "abs_widths"):
            widths = getattr(self, key)
            if not all(np.isfinite(w) and w > 0 for w in widths):
                bad(key, "must all be finite and > 0 (the exact model is evaluated after every stage)")
        if not isinstance(self.iterations, int) or self.iterations < 1:
            bad("iterations", "must be a whole number >= 1")
        if not self.learning_rate > 0:
            bad("learning_rate", "must be > 0")

    @property
    def stages(self) -> int:
        return len(self.sign_widths)


@pytree_dataclass
class RefineResult:
    """best: (dim,) the decision vector with the lowest exact energy; best_energy: J;
    stage_energy: (stages + 1,) exact energy at the start and after each stage;
    evaluations: energy-and-gradient evaluations (line-search trials included)."""

    best: jax.Array
    best_energy: jax.Array
    stage_energy: jax.Array
    evaluations: jax.Array


def _optimizer(spec: RefineSpec) -> optax.GradientTransformationExtraArgs:
    if spec.optimizer == "lbfgs":
        return optax.lbfgs()
    return optax.adam(spec.learning_rate)


def _minimise_stage(spec: RefineSpec, f: Callable[[jax.Array], jax.Array], z: jax.Array) -> tuple[jax.Array, jax.Array]:
    """Up to ``spec.iterations`` optimizer steps on f from z; returns (z, evaluations)."""
    opt = _optimizer(spec)
    value_and_grad = optax.value_and_grad_from_state(f) if spec.optimizer == "lbfgs" else jax.value_and_grad(f)

    def step(carry):
        z, state, it, _, evals = carry
        if spec.optimizer == "lbfgs":
            value, grad = value_and_grad(z, state=state)
            updates, state = opt.update(grad, state, z, value=value, grad=grad, value_fn=f)
            trials = optax.tree_utils.tree_get(state, "num_linesearch_steps")
        else:
            value, grad = value_and_grad(z)
            updates, state = opt.update(grad, state, z)
            trials = 1
        z_new = optax.apply_updates(z, updates)
        ok = jnp.all(jnp.isfinite(z_new))
        z_new = jnp.where(ok, z_new, z)
        return z_new, state, it + 1, jnp.where(ok, optax.tree_utils.tree_norm(grad), 0.0), evals + 1 + trials

    def cond(carry):
        _, _, it, gnorm, _ = carry
        return (it < spec.iterations) & (gnorm > spec.tolerance)

    carry = (z, opt.init(z), jnp.asarray(0), jnp.asarray(jnp.inf), jnp.asarray(0))
    z, _, _, _, evals = jax.lax.while_loop(cond, step, carry)
    return z, evals


@lru_cache(maxsize=32)
def compiled_refine(spec: RefineSpec) -> Callable[[Problem, jax.Array], RefineResult]:
    """The jitted refinement ``(problem, z0) -> RefineResult`` for a schedule.

    The stages are one ``lax.scan`` over the widths, so one stage body is compiled
    whatever the number of stages.
    """
    widths = (jnp.asarray(spec.sign_widths), jnp.asarray(spec.abs_widths))

    def refine(problem: Problem, z0: jax.Array) -> RefineResult:
        exact = lambda z: safe_fitness(total_energy(problem, z))[0]

        def stage(carry, w):
            z, best_z, best, evaluations = carry
            smoothing = Smoothing(sign_width=w[0], abs_width=w[1])
            z, evals = _minimise_stage(spec, lambda x: total_energy(problem, x, smoothing), z)
            e = exact(z)
            better = e < best
            best_z, best = jnp.where(better, z, best_z), jnp.where(better, e, best)
            return (z, best_z, best, evaluations + evals + 1), e

        e0 = exact(z0)
        (_, best_z, best, evaluations), energies = jax.lax.scan(stage, (z0, z0, e0, jnp.asarray(1)), widths)
        return RefineResult(best=best_z, best_energy=best, stage_energy=jnp.concatenate([e0[None], energies]), evaluations=evaluations)

    return jax.jit(refine)


def run_refine(spec: RefineSpec, problem: Problem, z0: jax.Array) -> tuple[RefineResult, dict[str, float]]:
    """Refine ``z0``; returns the result (host arrays) and timings (compile_s, run_s)."""
    z0 = jnp.asarray(z0)
    executable, compile_s = compiled(spec, compiled_refine(spec), problem, z0)
    result, run_s = run_timed(executable, problem, z0)
    return result, {"compile_s": compile_s, "run_s": run_s}


__all__ = ["RefineResult", "RefineSpec", "compiled_refine", "run_refine"]
