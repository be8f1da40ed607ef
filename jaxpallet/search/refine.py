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
from typing import Any

import jax
import jax.numpy as jnp
import optax

from jaxpallet._pytree import pytree_dataclass
from jaxpallet.records import Timing
from jaxpallet.search.problem import Problem, Smoothing, constraint_values, objective, safe_fitness, violation
from jaxpallet.search.programs import run_program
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


@dataclasses.dataclass(frozen=True)
class Minimiser:
    """An optimizer as the refinement uses it, built once from a :class:`RefineSpec`:
    an optax transformation (taking the extra arguments ``value``, ``grad``, ``value_fn``
    that a line search needs) and how to get an iterate's value and gradient (L-BFGS's
    line search has already computed them: they come from its state)."""

    transform: optax.GradientTransformationExtraArgs
    value_and_grad: Callable[[Callable[[jax.Array], jax.Array]], Callable[..., tuple[jax.Array, jax.Array]]]


def _plain_value_and_grad(f: Callable[[jax.Array], jax.Array]) -> Callable[..., tuple[jax.Array, jax.Array]]:
    grad_f = jax.value_and_grad(f)
    return lambda z, state: grad_f(z)


MINIMISERS: dict[str, Callable[[RefineSpec], Minimiser]] = {
    "lbfgs": lambda spec: Minimiser(optax.lbfgs(memory_size=spec.memory), optax.value_and_grad_from_state),
    "adam": lambda spec: Minimiser(optax.with_extra_args_support(optax.adam(spec.learning_rate)), _plain_value_and_grad),
}
"""``RefineSpec.optimizer`` → how to build its :class:`Minimiser`."""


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


def _minimise_stage(
    spec: RefineSpec, minimiser: Minimiser, f: Callable[[jax.Array], jax.Array], z: jax.Array, iterations: int
) -> tuple[jax.Array, jax.Array]:
    """Up to ``iterations`` optimizer steps on f from z; returns (z, evaluations)."""
    value_and_grad = minimiser.value_and_grad(f)

    def step(s: Step) -> Step:
        value, grad = value_and_grad(s.z, state=s.opt_state)
        updates, opt_state = minimiser.transform.update(grad, s.opt_state, s.z, value=value, grad=grad, value_fn=f)
        trials = optax.tree_utils.tree_get(opt_state, "num_linesearch_steps", 0)  # none without a line search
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

    start = Step(
        z=z, opt_state=minimiser.transform.init(z), iteration=jnp.asarray(0), grad_norm=jnp.asarray(jnp.inf), evaluations=jnp.asarray(0)
    )
    end = jax.lax.while_loop(cond, step, start)
    return end.z, end.evaluations


def _stage_body(spec: RefineSpec, problem: Problem, scale: jax.Array) -> Callable[[Stage, jax.Array], tuple[Stage, tuple]]:
    """One continuation stage at smoothing widths ``w`` = (sgn, |·|): a plain minimisation
    of the smoothed objective, or under limits ``al_rounds`` augmented-Lagrangian rounds;
    then the exact energy and violation of the iterate decide whether it is the best."""
    minimiser = MINIMISERS[spec.optimizer](spec)
    constrained = problem.constrained
    steps = max(1, spec.iterations // spec.al_rounds) if constrained else spec.iterations

    def minimise(z, smoothing, lam, rho):
        energy = lambda x: objective(problem, x, smoothing)
        if not constrained:
            return _minimise_stage(spec, minimiser, energy, z, steps)

        def lagrangian(x):
            g, g_rms = constraint_values(problem, x, smoothing)
            return energy(x) / scale + _phr(g, lam[0], rho) + _phr(g_rms, lam[1], rho)

        return _minimise_stage(spec, minimiser, lagrangian, z, steps)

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
        e, v = _exact(problem, z)
        better = _better(e, v, c.best_energy, c.best_violation, problem.slack)
        pick = lambda new, old: jnp.where(better, new, old)
        best = Stage(z, pick(z, c.best_z), pick(e, c.best_energy), pick(v, c.best_violation), lam, rho, c.evaluations + evals + 1)
        return best, (e, v)

    return stage


def _exact(problem: Problem, z: jax.Array) -> tuple[jax.Array, jax.Array]:
    """The exact (unsmoothed) objective of z (inf when not finite) and its worst violation
    of an enforced bound (0 without limits)."""
    e = safe_fitness(objective(problem, z))[0]
    return e, violation(problem, z) if problem.constrained else jnp.zeros(())


def refine_program(spec: RefineSpec) -> Callable[[Problem, jax.Array], RefineResult]:
    """The refinement ``(problem, z0) -> RefineResult`` for a schedule, to compile
    (:func:`jaxpallet.search.programs.compiled`).

    The stages are one ``lax.scan`` over the widths, so one stage body is compiled
    whatever the number of stages.
    """
    widths = jnp.stack([jnp.asarray(spec.sign_widths), jnp.asarray(spec.abs_widths)], axis=-1)

    def refine(problem: Problem, z0: jax.Array) -> RefineResult:
        e0, v0 = _exact(problem, z0)
        scale = jnp.maximum(e0, 1.0)  # the AL's energy unit (finite and positive)
        zeros = jnp.zeros(())
        lam0 = jax.tree_util.tree_map(jnp.zeros_like, constraint_values(problem, z0)) if problem.constrained else (zeros, zeros)
        start = Stage(z0, z0, e0, v0, lam0, jnp.asarray(spec.penalty), jnp.asarray(1))
        end, (energies, violations) = jax.lax.scan(_stage_body(spec, problem, scale), start, widths)
        return RefineResult(
            best=end.best_z,
            best_energy=end.best_energy,
            best_violation=end.best_violation,
            stage_energy=jnp.concatenate([e0[None], energies]),
            stage_violation=jnp.concatenate([v0[None], violations]),
            evaluations=end.evaluations,
        )

    return refine


def run_refine(spec: RefineSpec, problem: Problem, z0: jax.Array) -> tuple[RefineResult, Timing]:
    """Refine ``z0``; returns the result (host arrays) and its timing."""
    return run_program(refine_program, (spec,), problem, jnp.asarray(z0))


__all__ = ["MINIMISERS", "Minimiser", "RefineResult", "RefineSpec", "refine_program", "run_refine"]
