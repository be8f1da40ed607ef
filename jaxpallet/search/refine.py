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

Under limits (a problem with enforced bounds), each stage is a few rounds of an augmented
Lagrangian (Powell-Hestenes-Rockafellar, for inequalities): L-BFGS minimises

    E(z) / E0 + 1/(2ρ) Σ_k [max(0, λ_k + ρ g_k(z))² − λ_k²]

over every enforced limit, joint and sample k (g_k <= 0 is the constraint, from the
smoothed model), then λ ← max(0, λ + ρ g) and ρ grows where the violation did not fall
by 4x. The best iterate is then the lowest exact energy among those within the limits
(exact violation <= the problem's slack), or, while none is, the least violation.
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
from jaxpallet.search.problem import Problem, Smoothing, constraint_values, objective, safe_fitness, violation
from jaxpallet.spec import Choice, Real, Reals, Whole, field, invalid


@dataclasses.dataclass(frozen=True)
class RefineSpec:
    """A continuation schedule for gradient refinement. Hashable (it keys compilation).

    Attributes:
      optimizer: ``lbfgs`` (optax L-BFGS, zoom line search) or ``adam``.
      sign_widths: sgn smoothing width per stage, motor-shaft rad/s (decreasing).
      abs_widths: |·| smoothing width per stage, W (same length).
      iterations: optimizer steps per stage (at most; under limits, shared evenly by the
        stage's augmented-Lagrangian rounds).
      learning_rate: Adam's step size (ignored by L-BFGS).
      tolerance: a stage ends early when the gradient norm falls below this.
      memory: the number of past gradients L-BFGS keeps (optax's default is 10).
      al_rounds: augmented-Lagrangian rounds per stage under limits (each of up to
        ``iterations / al_rounds`` steps); without limits a stage is one plain minimisation.
      penalty: the initial penalty ρ of the augmented Lagrangian (on energies scaled by
        the start's, and constraints as ratios − 1).
      penalty_growth: ρ grows by this factor after a round that did not cut the
        violation by 4x (up to 1e8).
    """

    SETTING = "refinement setting"

    optimizer: str = field("lbfgs", rule=Choice(("lbfgs", "adam")))
    sign_widths: tuple[float, ...] = field((20.0, 5.0, 1.0, 0.25), rule=Reals(above=0.0))
    abs_widths: tuple[float, ...] = field((20.0, 5.0, 1.0, 0.25), rule=Reals(above=0.0))
    iterations: int = field(100, rule=Whole(min=1))
    learning_rate: float = field(1e-3, rule=Real(above=0.0))
    tolerance: float = field(1e-6, rule=Real(min=0.0))
    memory: int = field(10, rule=Whole(min=1))
    al_rounds: int = field(3, rule=Whole(min=1))
    penalty: float = field(1.0, rule=Real(above=0.0))
    penalty_growth: float = field(10.0, rule=Real(min=1.0))

    def check(self, prefix: str) -> None:
        """Rules between fields (``spec.from_config`` calls this last)."""
        if len(self.sign_widths) != len(self.abs_widths):
            raise invalid(prefix, self, "abs_widths", f"needs one width per stage, as sign_widths {self.sign_widths!r}")

    @property
    def stages(self) -> int:
        return len(self.sign_widths)


@pytree_dataclass
class RefineResult:
    """best: (dim,) the best decision vector (the lowest exact energy, within the limits
    when there are limits); best_energy: its energy, J; best_violation: its worst excess
    over an enforced bound (0 without limits); stage_energy, stage_violation: (stages + 1,)
    at the start and after each stage; evaluations: energy-and-gradient evaluations
    (line-search trials included)."""

    best: jax.Array
    best_energy: jax.Array
    best_violation: jax.Array
    stage_energy: jax.Array
    stage_violation: jax.Array
    evaluations: jax.Array


def _optimizer(spec: RefineSpec) -> optax.GradientTransformationExtraArgs:
    if spec.optimizer == "lbfgs":
        return optax.lbfgs(memory_size=spec.memory)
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
    """The loop state across stages: the current iterate, the best exact iterate, its
    energy and violation, the multipliers and penalty (under limits), and the evaluations
    used so far."""

    z: jax.Array
    best_z: jax.Array
    best_energy: jax.Array
    best_violation: jax.Array
    multipliers: tuple[jax.Array, jax.Array]
    penalty: jax.Array
    evaluations: jax.Array


def _better(e: jax.Array, v: jax.Array, best_e: jax.Array, best_v: jax.Array, slack: jax.Array) -> jax.Array:
    """Whether (energy e, violation v) beats the best so far: within the limits beats
    outside them; then the lower energy (within) or the lower violation (outside)."""
    ok, best_ok = v <= slack, best_v <= slack
    return jnp.where(ok == best_ok, jnp.where(ok, e < best_e, v < best_v), ok)


def _phr(g: jax.Array, lam: jax.Array, rho: jax.Array) -> jax.Array:
    """The PHR augmented-Lagrangian term for g <= 0: Σ [max(0, λ + ρ g)² − λ²] / (2ρ)."""
    return jnp.sum(jnp.maximum(lam + rho * g, 0.0) ** 2 - lam**2) / (2.0 * rho)


def _minimise_stage(spec: RefineSpec, f: Callable[[jax.Array], jax.Array], z: jax.Array, iterations: int) -> tuple[jax.Array, jax.Array]:
    """Up to ``iterations`` optimizer steps on f from z; returns (z, evaluations)."""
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
        return (s.iteration < iterations) & (s.grad_norm > spec.tolerance)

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
        exact = lambda z: safe_fitness(objective(problem, z))[0]
        constrained = problem.constrained
        exact_violation = (lambda z: violation(problem, z)) if constrained else (lambda z: jnp.zeros(()))
        e0, v0 = exact(z0), exact_violation(z0)
        scale = jnp.maximum(e0, 1.0)  # the AL's energy unit (finite and positive)

        def minimise(z, smoothing, lam, rho):
            energy = lambda x: objective(problem, x, smoothing)
            if not constrained:
                return _minimise_stage(spec, energy, z, spec.iterations)

            def lagrangian(x):
                g, g_rms = constraint_values(problem, x, smoothing)
                return energy(x) / scale + _phr(g, lam[0], rho) + _phr(g_rms, lam[1], rho)

            return _minimise_stage(spec, lagrangian, z, max(1, spec.iterations // spec.al_rounds))

        def al_round(carry, _):
            z, lam, rho, smoothing, evaluations, worst = carry
            z, evals = minimise(z, smoothing, lam, rho)
            g, g_rms = constraint_values(problem, z, smoothing)
            lam = (jnp.maximum(lam[0] + rho * g, 0.0), jnp.maximum(lam[1] + rho * g_rms, 0.0))
            v = jnp.maximum(jnp.max(g), jnp.max(g_rms))
            rho = jnp.where(v > 0.25 * worst, jnp.minimum(rho * spec.penalty_growth, 1e8), rho)
            return (z, lam, rho, smoothing, evaluations + evals + 1, jnp.maximum(v, 0.0)), None

        def stage(c: Stage, w):
            smoothing = Smoothing(sign_width=w[0], abs_width=w[1])
            if constrained:
                start = (c.z, c.multipliers, c.penalty, smoothing, jnp.asarray(0), jnp.asarray(jnp.inf))
                (z, lam, rho, _, evals, _), _ = jax.lax.scan(al_round, start, None, length=spec.al_rounds)
            else:
                z, evals = minimise(c.z, smoothing, c.multipliers, c.penalty)
                lam, rho = c.multipliers, c.penalty
            e, v = exact(z), exact_violation(z)
            better = _better(e, v, c.best_energy, c.best_violation, problem.slack)
            return Stage(
                z=z,
                best_z=jnp.where(better, z, c.best_z),
                best_energy=jnp.where(better, e, c.best_energy),
                best_violation=jnp.where(better, v, c.best_violation),
                multipliers=lam,
                penalty=rho,
                evaluations=c.evaluations + evals + 1,
            ), (e, v)

        lam0 = jax.tree_util.tree_map(jnp.zeros_like, constraint_values(problem, z0)) if constrained else (jnp.zeros(()), jnp.zeros(()))
        start = Stage(
            z=z0,
            best_z=z0,
            best_energy=e0,
            best_violation=v0,
            multipliers=lam0,
            penalty=jnp.asarray(spec.penalty),
            evaluations=jnp.asarray(1),
        )
        end, (energies, violations) = jax.lax.scan(stage, start, widths)
        return RefineResult(
            best=end.best_z,
            best_energy=end.best_energy,
            best_violation=end.best_violation,
            stage_energy=jnp.concatenate([e0[None], energies]),
            stage_violation=jnp.concatenate([v0[None], violations]),
            evaluations=end.evaluations,
        )

    return jax.jit(refine)


def run_refine(spec: RefineSpec, problem: Problem, z0: jax.Array) -> tuple[RefineResult, dict[str, float]]:
    """Refine ``z0``; returns the result (host arrays) and timings (compile_s, run_s)."""
    z0 = jnp.asarray(z0)
    executable, compile_s = compiled(spec, compiled_refine(spec), problem, z0)
    result, run_s = run_timed(executable, problem, z0)
    return result, {"compile_s": compile_s, "run_s": run_s}


__all__ = ["RefineResult", "RefineSpec", "compiled_refine", "run_refine"]
