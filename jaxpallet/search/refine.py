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
from collections.abc import Callable
from functools import lru_cache
from typing import Any

import jax
import jax.numpy as jnp
import optax

from jaxpallet._pytree import pytree_dataclass
from jaxpallet.search._compile import compiled, run_timed
from jaxpallet.search.problem import Problem, Smoothing, safe_fitness, total_energy
from jaxpallet.spec import Choice, Real, Reals, Whole, field, invalid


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

    SETTING = "refinement setting"

    optimizer: str = field("lbfgs", rule=Choice(("lbfgs", "adam")))
    sign_widths: tuple[float, ...] = field((20.0, 5.0, 1.0, 0.25), rule=Reals(above=0.0))
    abs_widths: tuple[float, ...] = field((20.0, 5.0, 1.0, 0.25), rule=Reals(above=0.0))
    iterations: int = field(100, rule=Whole(min=1))
    learning_rate: float = field(1e-3, rule=Real(above=0.0))
    tolerance: float = field(1e-6, rule=Real(min=0.0))

    def check(self, prefix: str) -> None:
        """Rules between fields (``spec.from_config`` calls this last)."""
        if len(self.sign_widths) != len(self.abs_widths):
            raise invalid(prefix, self, "abs_widths", f"needs one width per stage, as sign_widths {self.sign_widths!r}")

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


@pytree_dataclass
class Step:
    """The loop state of one stage's optimizer: iterate, optimizer state, steps taken,
    last gradient norm, energy evaluations used (line-search trials included)."""

    z: jax.Array
    opt_state: Any
    iteration: jax.Array
    grad_norm: jax.Array
    evaluations: jax.Array


@pytree_dataclass
class Stage:
    """The loop state across stages: the current iterate, the best exact iterate and its
    energy, and the evaluations used so far."""

    z: jax.Array
    best_z: jax.Array
    best_energy: jax.Array
    evaluations: jax.Array


def _minimise_stage(spec: RefineSpec, f: Callable[[jax.Array], jax.Array], z: jax.Array) -> tuple[jax.Array, jax.Array]:
    """Up to ``spec.iterations`` optimizer steps on f from z; returns (z, evaluations)."""
    opt = _optimizer(spec)
    value_and_grad = optax.value_and_grad_from_state(f) if spec.optimizer == "lbfgs" else jax.value_and_grad(f)

    def step(s: Step) -> Step:
        if spec.optimizer == "lbfgs":
            value, grad = value_and_grad(s.z, state=s.opt_state)
            updates, opt_state = opt.update(grad, s.opt_state, s.z, value=value, grad=grad, value_fn=f)
            trials = optax.tree_utils.tree_get(opt_state, "num_linesearch_steps")
        else:
            value, grad = value_and_grad(s.z)
            updates, opt_state = opt.update(grad, s.opt_state, s.z)
            trials = 1
        z_new = optax.apply_updates(s.z, updates)
        ok = jnp.all(jnp.isfinite(z_new))
        return Step(
            z=jnp.where(ok, z_new, s.z),
            opt_state=opt_state,
            iteration=s.iteration + 1,
            grad_norm=jnp.where(ok, optax.tree_utils.tree_norm(grad), 0.0),
            evaluations=s.evaluations + 1 + trials,
        )

    def cond(s: Step):
        return (s.iteration < spec.iterations) & (s.grad_norm > spec.tolerance)

    start = Step(z=z, opt_state=opt.init(z), iteration=jnp.asarray(0), grad_norm=jnp.asarray(jnp.inf), evaluations=jnp.asarray(0))
    end = jax.lax.while_loop(cond, step, start)
    return end.z, end.evaluations


@lru_cache(maxsize=32)
def compiled_refine(spec: RefineSpec) -> Callable[[Problem, jax.Array], RefineResult]:
    """The jitted refinement ``(problem, z0) -> RefineResult`` for a schedule.

    The stages are one ``lax.scan`` over the widths, so one stage body is compiled
    whatever the number of stages.
    """
    widths = (jnp.asarray(spec.sign_widths), jnp.asarray(spec.abs_widths))

    def refine(problem: Problem, z0: jax.Array) -> RefineResult:
        exact = lambda z: safe_fitness(total_energy(problem, z))[0]

        def stage(c: Stage, w):
            smoothing = Smoothing(sign_width=w[0], abs_width=w[1])
            z, evals = _minimise_stage(spec, lambda x: total_energy(problem, x, smoothing), c.z)
            e = exact(z)
            better = e < c.best_energy
            return Stage(
                z=z,
                best_z=jnp.where(better, z, c.best_z),
                best_energy=jnp.where(better, e, c.best_energy),
                evaluations=c.evaluations + evals + 1,
            ), e

        e0 = exact(z0)
        end, energies = jax.lax.scan(stage, Stage(z=z0, best_z=z0, best_energy=e0, evaluations=jnp.asarray(1)), widths)
        return RefineResult(
            best=end.best_z, best_energy=end.best_energy, stage_energy=jnp.concatenate([e0[None], energies]), evaluations=end.evaluations
        )

    return jax.jit(refine)


def run_refine(spec: RefineSpec, problem: Problem, z0: jax.Array) -> tuple[RefineResult, dict[str, float]]:
    """Refine ``z0``; returns the result (host arrays) and timings (compile_s, run_s)."""
    z0 = jnp.asarray(z0)
    executable, compile_s = compiled(spec, compiled_refine(spec), problem, z0)
    result, run_s = run_timed(executable, problem, z0)
    return result, {"compile_s": compile_s, "run_s": run_s}


__all__ = ["RefineResult", "RefineSpec", "compiled_refine", "run_refine"]
