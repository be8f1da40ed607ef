"""Gradient refinement with optax: smoothed model, continuation to the exact one.

The energy is differentiable almost everywhere, but |P| (no regeneration, eq 57) and
sgn(θ̇) (Stribeck friction) have kinks and jumps exactly where an optimum likes to sit
(a joint that pauses, a power that touches zero). Refinement therefore minimises a
smoothed energy, sgn(ω) → tanh(ω/w_ω) and |P| → √(P² + w_P²) − w_P, in stages whose
widths shrink towards zero (continuation), each stage warm-started from the last, with
optax's L-BFGS (its zoom line search) or Adam. The energy is minimised in units of the
start's exact energy E0 (E / E0), so that the stopping tolerance on the gradient's norm
means the same for every task and order.

After every stage the *exact* (unsmoothed) energy of the iterate is computed, and the
refinement returns the decision vector with the lowest exact energy among the start and
all stages. So refinement never makes a result worse, and the energy it reports is always
the exact model's.

Without limits the joints' ranges add a penalty that is 0 inside them
(:func:`~jaxpallet.search.objective.penalised_objective`). Under limits (a problem with enforced
bounds, or a cell to clear), each stage is a few rounds of an augmented Lagrangian
(Powell-Hestenes-Rockafellar, for inequalities; the joints' ranges and the clearance are
constraints like the ratings): L-BFGS minimises

    E(z) / E0 + 1/(2ρ) Σ_k [max(0, λ_k + ρ g_k(z))² − λ_k²]

over every enforced limit, joint and sample k (g_k <= 0 is the constraint, from the
smoothed model), then λ ← max(0, λ + ρ g) and ρ grows where the violation did not fall
by 4x. The best iterate is then the lowest exact energy among those within the limits
(exact violation <= the problem's slack), or, while none is, the least violation.

**One program, one evaluation.** A schedule's numbers (the widths of every stage, the
steps per stage, the tolerance, the rounds and the penalty) are *arguments* of the
compiled program (:class:`Schedule`), not constants of it: every schedule of one
optimizer and memory runs in the same program, per problem shape (:func:`engine_settings`).
And the program evaluates the model in exactly one place. It is one ``while_loop`` whose
every iteration evaluates the merit, its gradient and the constraint values at one point
(:func:`_evaluate`) and then advances a small state machine (:class:`Mode`): a fresh start
of a minimisation, a trial of optax's zoom line search, the end of an augmented-Lagrangian
round, the exact check at the end of a stage. optax's L-BFGS runs unchanged: its direction
(``optax.scale_by_lbfgs``) and its zoom line search (the ``init``/``step`` functions of
``optax._src.linesearch.zoom_linesearch``), whose next trial step is computed here before
the evaluation (:func:`_next_stepsize`, the same formulas) and whose step is then handed
the evaluated value and gradient. XLA compiles the model's value and gradient once instead
of once per call site of optax's loop (three, and five more forward passes for the exact
checks): the program is about a third of the size and compiles in about a third of the time.
"""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import optax
from optax._src import linesearch as _optax_linesearch
from optax._src import numerics as _optax_numerics

from jaxpallet._pytree import pytree_dataclass
from jaxpallet.io.configs import load_preset
from jaxpallet.records import Timing
from jaxpallet.search.objective import limit_terms, penalised_objective
from jaxpallet.search.problem import Problem, Smoothing, for_one
from jaxpallet.search.programs import run_program
from jaxpallet.spec import Choice, Real, Reals, Whole, field, from_config, invalid

STAGE_CAPACITY = 16
"""Stages a compiled refinement holds (a schedule of more stages gets a program with room
for the next multiple of this): unused stages cost nothing, they are never entered."""
UNBUDGETED = 2**30
"""The evaluation budget of a schedule without one."""

MAX_LINESEARCH_STEPS = 20
"""The zoom line search's trials per step (``optax.lbfgs``'s default)."""
PENALTY_CAP = 1e8
"""The augmented Lagrangian's penalty ρ grows no further (on energies in units of the
start's and constraints as ratios − 1: beyond it the merit's curvature swamps the energy's)."""
PENALTY_PROGRESS = 0.25
"""A round that leaves the violation above this fraction of the last round's grows ρ (by
``penalty_growth``): the violation must fall 4x a round for ρ to stay."""


@dataclasses.dataclass(frozen=True)
class RefineSpec:
    """A continuation schedule for gradient refinement (hashable).

    Attributes:
      optimizer: ``lbfgs`` (optax L-BFGS, zoom line search) or ``adam``.
      sign_widths: sgn smoothing width per stage, motor-shaft rad/s (decreasing).
      abs_widths: |·| smoothing width per stage, W (same length).
      iterations: optimizer steps per stage (at most; under limits, shared evenly by the
        stage's augmented-Lagrangian rounds).
      learning_rate: Adam's step size (ignored by L-BFGS).
      tolerance: a stage ends early when the norm of the merit's gradient falls below this.
        The merit is the energy in units of the start's exact energy, E / E0 (plus the range
        penalty, or the augmented Lagrangian's terms), so the tolerance is dimensionless per
        unit of the decision vector: 1e-6 stops where a unit step would change the energy
        by about 1e-6 E0 (about 1 mJ on the paper's task), whatever the task or order.
      memory: the number of past gradients L-BFGS keeps (optax's default is 10).
      memory_capacity: the memory rows the compiled program holds (0: ``memory``); a
        schedule keeps ``memory`` of them and leaves the rest unused, with the same
        arithmetic as a program of exactly ``memory`` rows, so that refinements of several
        memories share one program (a sweep's: one compile a bucket, not three). Each step
        costs a pass over all the rows (about 0.35 µs a row on this machine's CPU).
      al_rounds: augmented-Lagrangian rounds per stage under limits (each of up to
        ``iterations / al_rounds`` steps); without limits a stage is one plain minimisation.
      penalty: the initial penalty ρ of the augmented Lagrangian (on energies scaled by
        the start's, and constraints as ratios − 1).
      penalty_growth: ρ grows by this factor after a round that did not cut the
        violation by 4x (:data:`PENALTY_PROGRESS`; up to :data:`PENALTY_CAP`).
      evaluations: a budget of model evaluations (0: none): where it is spent, the
        refinement evaluates its current iterate exactly and stops (the online planner
        sets it from a call's deadline).

    Only ``optimizer`` and ``memory_capacity`` (else ``memory``) shape the compiled program
    (:func:`engine_settings`); every other value is an argument of it (:func:`schedule`).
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
    evaluations: int = field(0, rule=Whole(min=0), added="0.3.0")
    memory_capacity: int = field(0, rule=Whole(min=0), fingerprinted=False)

    def check(self, prefix: str) -> None:
        """Rules between fields (``spec.from_config`` calls this last)."""
        if len(self.sign_widths) != len(self.abs_widths):
            raise invalid(prefix, self, "abs_widths", f"needs one width per stage, as sign_widths {self.sign_widths!r}")
        if self.memory_capacity and self.memory_capacity < self.memory:
            raise invalid(prefix, self, "memory_capacity", f"must be 0 or at least memory ({self.memory})")

    @property
    def stages(self) -> int:
        return len(self.sign_widths)


@pytree_dataclass
class Schedule:
    """A :class:`RefineSpec`'s numbers as arguments of the compiled refinement.

    widths: (capacity, 2) the (sgn, |·|) widths of each stage (padded with the last);
    stages: stages in use; iterations, tolerance, al_rounds, penalty, penalty_growth,
    learning_rate, memory: as in the spec; evaluations: the budget (a large number for none)."""

    widths: jax.Array
    stages: jax.Array
    iterations: jax.Array
    tolerance: jax.Array
    al_rounds: jax.Array
    penalty: jax.Array
    penalty_growth: jax.Array
    learning_rate: jax.Array
    evaluations: jax.Array
    memory: jax.Array


def capacity(stages: int) -> int:
    """The stage capacity of the program that runs ``stages`` stages."""
    return STAGE_CAPACITY * max(1, -(-stages // STAGE_CAPACITY))


def schedule(spec: RefineSpec) -> Schedule:
    """The arguments of the compiled refinement for a spec (host arrays)."""
    widths = np.stack([np.asarray(spec.sign_widths, float), np.asarray(spec.abs_widths, float)], axis=-1)
    pad = capacity(spec.stages) - spec.stages
    widths = np.concatenate([widths, np.repeat(widths[-1:], pad, axis=0)])
    return Schedule(
        widths=widths,
        stages=np.asarray(spec.stages, np.int32),
        iterations=np.asarray(spec.iterations, np.int32),
        tolerance=np.asarray(spec.tolerance, float),
        al_rounds=np.asarray(spec.al_rounds, np.int32),
        penalty=np.asarray(spec.penalty, float),
        penalty_growth=np.asarray(spec.penalty_growth, float),
        learning_rate=np.asarray(spec.learning_rate, float),
        evaluations=np.asarray(spec.evaluations or UNBUDGETED, np.int32),
        memory=np.asarray(spec.memory, np.int32),
    )


def engine_settings(spec: RefineSpec) -> tuple[str, int]:
    """What of a spec the compiled program depends on: the optimizer, and L-BFGS's memory
    rows (the shape of its buffers: ``memory_capacity``, else ``memory``; Adam has none)."""
    return spec.optimizer, (spec.memory_capacity or spec.memory) if spec.optimizer == "lbfgs" else 0


@pytree_dataclass
class RefineResult:
    """best: (dim,) the best decision vector (the lowest exact energy, within the limits
    when there are limits); best_energy: its energy, J; best_violation: its worst excess
    over an enforced bound (0 without limits); stage_energy, stage_violation: (stages + 1,)
    at the start and after each stage (padded to the program's capacity inside it);
    evaluations: model evaluations (value and gradient, line-search trials and the exact
    checks included); mismatch: the largest difference between the step size evaluated
    for a line-search trial and the one optax's step took (0: the same algorithm as
    optax's own loop)."""

    best: jax.Array
    best_energy: jax.Array
    best_violation: jax.Array
    stage_energy: jax.Array
    stage_violation: jax.Array
    evaluations: jax.Array
    mismatch: jax.Array


class Mode(enum.IntEnum):
    """What the refinement's loop does with the evaluation of its current iteration."""

    FRESH = 0  # start a minimisation at x (a new stage or round: new widths or multipliers)
    STEP = 1  # a trial of the line search (L-BFGS), or an optimizer step at x (Adam)
    ROUND_END = 2  # the smoothed constraints at x: the multiplier update of an AL round
    EXACT = 3  # the exact energy and violation at x: the end of a stage (or the start)
    DONE = 4


@pytree_dataclass
class Evaluation:
    """The merit (the energy in units of the start's, plus the joints' range penalty; or
    the augmented Lagrangian under limits) and its gradient at a point, the energy there,
    J, and the constraint values (g (4, 3, N), g_rms (3,), g_cell (R,), as
    :func:`~jaxpallet.search.objective.limit_terms` gives them; zeros without limits) at the
    widths it was evaluated with."""

    merit: jax.Array
    grad: jax.Array
    energy: jax.Array
    g: jax.Array
    g_rms: jax.Array
    g_cell: jax.Array

    def violation(self) -> jax.Array:
        """The worst excess over a constraint (0 when every one holds)."""
        return jnp.maximum(jnp.maximum(jnp.max(self.g), jnp.maximum(jnp.max(self.g_rms), jnp.max(self.g_cell))), 0.0)


def _phr(g: jax.Array, lam: jax.Array, rho: jax.Array) -> jax.Array:
    """The PHR augmented-Lagrangian term for g <= 0: Σ [max(0, λ + ρ g)² − λ²] / (2ρ)."""
    return jnp.sum(jnp.maximum(lam + rho * g, 0.0) ** 2 - lam**2) / (2.0 * rho)


def _evaluate(problem: Problem, x: jax.Array, w: jax.Array, lam: tuple, rho: jax.Array, scale: jax.Array) -> Evaluation:
    """The one place the refinement evaluates the model: the merit at ``x`` with widths
    ``w`` = (sgn, |·|) (0: the exact model), its gradient and what it is made of."""
    smoothing = Smoothing(sign_width=w[0], abs_width=w[1])

    def merit(z):
        if not problem.constrained:
            e, penalty = penalised_objective(problem, z, smoothing)
            zero = jnp.zeros(())
            return e / scale + penalty, (e, zero, zero, zero)
        e, g, g_rms, g_cell = limit_terms(problem, z, smoothing)
        return e / scale + _phr(g, lam[0], rho) + _phr(g_rms, lam[1], rho) + _phr(g_cell, lam[2], rho), (e, g, g_rms, g_cell)

    (m, (e, g, g_rms, g_cell)), grad = jax.value_and_grad(merit, has_aux=True)(x)
    return Evaluation(merit=m, grad=grad, energy=e, g=g, g_rms=g_rms, g_cell=g_cell)


def _better(e: jax.Array, v: jax.Array, best_e: jax.Array, best_v: jax.Array, slack: jax.Array) -> jax.Array:
    """Whether (energy e, violation v) beats the best so far: within the limits beats
    outside them; then the lower energy (within) or the lower violation (outside)."""
    ok, best_ok = v <= slack, best_v <= slack
    return jnp.where(ok == best_ok, jnp.where(ok, e < best_e, v < best_v), ok)


# ----------------------------------------------------------------------------- optimizers


@dataclasses.dataclass(frozen=True)
class Stepper:
    """An optimizer as the refinement's loop drives it, one evaluation at a time:

    - ``init(x) -> state``: a fresh optimizer state at x (a new minimisation);
    - ``memory(x) -> memory``: the optimizer's large arrays (L-BFGS's past steps and
      gradient changes), kept apart from ``state``;
    - ``begin(state, x, value, grad, sched) -> state``: start a step from x, whose merit
      and gradient are known (it may only note that a step is to begin: ``settle`` does the
      rest);
    - ``settle(state, memory, sched) -> (state, memory)``: after each loop turn, outside
      the state machine's branches, whatever ``begin`` left to do with the memory;
    - ``point(state, x) -> point``: where the step's next evaluation is;
    - ``advance(state, evaluation, x) -> (state, finished, x_new, value_new, grad_new,
      grad_start)``: take the evaluation; when the step is finished, the new iterate, its
      merit and gradient (a non-finite merit: unknown, to be evaluated at x_new) and the
      gradient at the step's start (its norm is the stopping test).

    Why the memory is apart: the loop's state machine is a ``lax.switch`` of nested
    ``lax.cond`` calls, and XLA copies every array a branch hands back unchanged. L-BFGS's
    memory (2 x 200 x the decision's length) went through them each evaluation: at M = 600
    the copies cost about as much as the model. Outside the branches it is written in place,
    one row a step, and only read inside them."""

    init: Callable
    memory: Callable
    begin: Callable
    settle: Callable
    point: Callable
    advance: Callable


def _next_stepsize(ls: Any, increase_factor: float = 2.0) -> jax.Array:
    """The step size optax's zoom line search tries next from state ``ls``: the same
    formulas as its ``_search_interval`` (the first guess, then doubling) and
    ``_zoom_into_interval`` (cubic, else quadratic, else bisection, with its safeguards)."""
    search = jnp.where(ls.count == 0, ls.stepsize_guess, increase_factor * ls.stepsize)
    low, high = ls.low, ls.high
    delta = jnp.abs(high - low)
    left, right = jnp.minimum(high, low), jnp.maximum(high, low)
    cubic = _optax_linesearch._cubicmin(low, ls.value_low, ls.slope_low, high, ls.value_high, ls.cubic_ref, ls.value_cubic_ref)
    use_cubic = (cubic > left + 0.2 * delta) & (cubic < right - 0.2 * delta)
    quad = _optax_linesearch._quadmin(low, ls.value_low, ls.slope_low, high, ls.value_high)
    use_quad = ~use_cubic & (quad > left + 0.1 * delta) & (quad < right - 0.1 * delta)
    middle = jnp.where(use_cubic, cubic, ls.cubic_ref)
    middle = jnp.where(use_quad, quad, middle)
    middle = jnp.where(~use_cubic & ~use_quad, (low + high) / 2.0, middle)
    return jnp.where(ls.interval_found, middle, search)


def _precondition(
    updates: jax.Array, steps: jax.Array, changes: jax.Array, rhos: jax.Array, scale: jax.Array, index: jax.Array, size: jax.Array
) -> jax.Array:
    """optax's L-BFGS direction (``optax._src.transform._precondition_by_lbfgs``, the
    two-loop recursion, the same operations in the same order) over a memory whose unused
    rows (weight 0) are skipped rather than zero: a fresh minimisation resets the weights,
    not the rows (with zero rows optax's pass leaves the vector as it is, and so does this).
    ``size``: the rows in use, a ring from ``index`` (the oldest); the rows beyond it are
    never written, so they are skipped too, first, and the pairs are visited in the same
    order as by a program of ``size`` rows."""
    m = rhos.shape[0]
    k = jnp.arange(m)
    indices = jnp.where(k < size, (index + k) % size, k)

    def right_product(vec, i):
        alpha = jnp.where(rhos[i] == 0.0, 0.0, rhos[i] * optax.tree.real(optax.tree.vdot(steps[i], vec)))
        new = optax.tree.cast_like(optax.tree.add_scale(vec, -alpha, changes[i]), vec)
        return jnp.where(rhos[i] == 0.0, vec, new), alpha

    out, alphas = jax.lax.scan(right_product, updates, indices, reverse=True)
    out = optax.tree.scale(scale, out)

    def left_product(vec, i_alpha):
        i, alpha = i_alpha
        beta = rhos[i] * optax.tree.real(optax.tree.vdot(changes[i], vec))
        new = optax.tree.cast_like(optax.tree.add_scale(vec, alpha - beta, steps[i]), vec)
        return jnp.where(rhos[i] == 0.0, vec, new), beta

    out, _ = jax.lax.scan(left_product, out, (indices, alphas))
    return out


@pytree_dataclass
class LbfgsState:
    """L-BFGS inside the loop: optax's preconditioner state (``optax.scale_by_lbfgs``'s:
    the step count, the last iterate and gradient, the pairs' weights; its two memories
    are the loop's ``memory``), the line search's state, the direction of the current
    step, the merit's gradient at the step's start, the largest trial-point mismatch seen,
    and a step to begin (``settle``) at ``at`` with merit ``value`` and gradient ``grad``."""

    count: jax.Array
    params: jax.Array
    updates: jax.Array
    weights: jax.Array
    ls: Any
    direction: jax.Array
    grad_start: jax.Array
    mismatch: jax.Array
    pending: jax.Array
    at: jax.Array
    value: jax.Array
    grad: jax.Array


def _lbfgs(memory: int) -> Stepper:
    """optax's L-BFGS (``optax.lbfgs`` with its defaults: the scaled-identity start, the
    zoom line search of 20 trials from the step size 1), one evaluation per loop turn. The
    preconditioner is ``optax.scale_by_lbfgs``'s update, its memory kept by the loop
    (:class:`Stepper`): the same arithmetic."""
    init_ls, step_ls, continue_ls = _optax_linesearch.zoom_linesearch(max_linesearch_steps=MAX_LINESEARCH_STEPS)

    def init(x):
        ls = init_ls(x, x, value=jnp.zeros((), x.dtype), grad=x, initial_guess_strategy="one")
        zero, zeros = jnp.zeros((), x.dtype), jnp.zeros_like(x)
        return LbfgsState(
            count=jnp.asarray(0, dtype=jnp.int32), params=zeros, updates=zeros, weights=jnp.zeros(memory), ls=ls,
            direction=zeros, grad_start=zeros, mismatch=zero, pending=jnp.asarray(False), at=zeros, value=zero, grad=zeros,
        )  # fmt: skip

    def stacked(x):
        return (jnp.zeros((memory, *x.shape), x.dtype), jnp.zeros((memory, *x.shape), x.dtype))

    def begin(s, x, value, grad, sched):
        return s.replace(pending=jnp.asarray(True), at=x, value=value, grad=grad)

    def settle(s, mem, sched):
        # optax.scale_by_lbfgs's update_fn (its formulas in its order), the pair written in place
        steps, changes = mem
        go, count, x, grad, size = s.pending, s.count, s.at, s.grad, sched.memory
        index, previous = count % size, (count - 1) % size
        diff_params, diff_updates = optax.tree.sub(x, s.params), optax.tree.sub(grad, s.updates)
        vdot = optax.tree.real(optax.tree.vdot(diff_updates, diff_params))
        weight = jnp.where(vdot == 0.0, 0.0, 1.0 / vdot)
        diff_params, diff_updates, weight = (jnp.where(count > 0, a, jnp.zeros_like(a)) for a in (diff_params, diff_updates, weight))
        steps = steps.at[previous].set(jnp.where(go, diff_params, steps[previous]))
        changes = changes.at[previous].set(jnp.where(go, diff_updates, changes[previous]))

        def start(s):
            weights = s.weights.at[previous].set(weight)
            numerator = optax.tree.real(optax.tree.vdot(diff_updates, diff_params))
            denominator = optax.tree.norm(diff_updates, squared=True)
            scale = jnp.where(denominator > 0.0, numerator / denominator, 1.0)
            capped_inv_norm = jnp.minimum(1.0, 1.0 / optax.tree.norm(jax.lax.stop_gradient(grad)))
            scale = jnp.where(count > 0, scale, capped_inv_norm)
            d = -_precondition(grad, steps, changes, weights, scale, index, size)
            ls = init_ls(d, x, value=s.value, grad=grad, initial_guess_strategy="one")
            count_next = _optax_numerics.safe_increment(count)
            s = s.replace(count=count_next, params=x, updates=grad, weights=weights, ls=ls, direction=d, grad_start=grad)
            return s.replace(pending=jnp.asarray(False))

        return jax.lax.cond(go, start, lambda s: s, s), (steps, changes)

    def point(s, x):
        return s.ls.params + _next_stepsize(s.ls) * s.ls.updates

    def advance(s, ev: Evaluation, x):
        tried = _next_stepsize(s.ls)
        ls = step_ls(s.ls, value_and_grad_fn=lambda step: (ev.merit, ev.grad), fn_kwargs={})
        # the step size optax's step took (unless it fell back on its safe step) is the one evaluated
        gap = jnp.where(ls.failed, 0.0, jnp.abs(ls.stepsize - tried))
        x_new = s.ls.params + ls.stepsize * s.direction
        s = s.replace(ls=ls, mismatch=jnp.maximum(s.mismatch, gap))
        return s, ~continue_ls(ls), x_new, ls.value, ls.grad, s.grad_start

    return Stepper(init, stacked, begin, settle, point, advance)


def _adam() -> Stepper:
    """optax's Adam, its learning rate an argument (``optax.inject_hyperparams``): one
    evaluation, at the iterate, per step."""
    transform = optax.inject_hyperparams(optax.adam)(learning_rate=1.0)

    def begin(s, x, value, grad, sched):
        hyper = dict(s.hyperparams, learning_rate=jnp.asarray(sched.learning_rate, x.dtype))
        return s._replace(hyperparams=hyper)

    def advance(s, ev: Evaluation, x):
        updates, s = transform.update(ev.grad, s, x)
        return s, jnp.asarray(True), x + updates, ev.merit, ev.grad, ev.grad

    return Stepper(transform.init, lambda x: (), begin, lambda s, memory, sched: (s, memory), lambda s, x: x, advance)


STEPPERS: dict[str, Callable[[int], Stepper]] = {"lbfgs": _lbfgs, "adam": lambda memory: _adam()}
"""``RefineSpec.optimizer`` → its :class:`Stepper` (of an L-BFGS memory)."""


# ----------------------------------------------------------------------------- the loop


@pytree_dataclass
class Lagrangian:
    """The augmented Lagrangian's state: the round of the stage, the multipliers of the
    constraints (g, g_rms, g_cell), the penalty, and the last round's worst violation (inf
    at a stage's start)."""

    round: jax.Array
    lam: tuple[jax.Array, jax.Array, jax.Array]
    rho: jax.Array
    worst: jax.Array


@pytree_dataclass
class Best:
    """The best exact iterate so far (:func:`_better`: within the limits first) and the
    exact energy and violation at the start and after each stage."""

    x: jax.Array
    energy: jax.Array
    violation: jax.Array
    stage_energy: jax.Array
    stage_violation: jax.Array


@pytree_dataclass
class Loop:
    """The refinement's loop state (see :class:`Mode`): what it does next, the iterate and
    the optimizer's state, where it is in the schedule, the augmented Lagrangian, the best
    so far, and the evaluations spent."""

    mode: jax.Array
    x: jax.Array  # the iterate
    opt: Any  # the optimizer's state
    iteration: jax.Array  # steps taken in the current minimisation
    stage: jax.Array  # -1 before the start's exact check
    scale: jax.Array  # the merit's energy unit: the start's exact energy
    al: Lagrangian
    best: Best
    evaluations: jax.Array
    memory: Any = ()  # the optimizer's large arrays (Stepper.memory): never inside the branches


def _transitions(stepper: Stepper, problem: Problem, sched: Schedule) -> dict[Mode, Callable[[Loop, Evaluation], Loop]]:
    """What each :class:`Mode` does with its evaluation: ``(loop, evaluation) -> loop``."""
    constrained = problem.constrained
    steps = jnp.maximum(1, sched.iterations // sched.al_rounds) if constrained else sched.iterations
    end_mode = Mode.ROUND_END if constrained else Mode.EXACT

    def fresh(c: Loop, ev: Evaluation) -> Loop:
        # a new minimisation starts with a fresh optimizer; a re-evaluation inside one
        # (the line search ended on a non-finite merit) keeps its memory
        opt = jax.lax.cond(c.iteration > 0, lambda: c.opt, lambda: stepper.init(c.x))
        opt = stepper.begin(opt, c.x, ev.merit, ev.grad, sched)
        return c.replace(mode=jnp.asarray(Mode.STEP), opt=opt)

    def step(c: Loop, ev: Evaluation) -> Loop:
        opt, finished, x_new, v_new, g_new, g_start = stepper.advance(c.opt, ev, c.x)

        def finish(c: Loop) -> Loop:
            ok = jnp.all(jnp.isfinite(x_new))
            iteration = c.iteration + 1
            going = (iteration < steps) & (jnp.where(ok, optax.tree_utils.tree_norm(g_start), 0.0) > sched.tolerance)
            known = jnp.isfinite(v_new)  # else evaluate afresh at the new iterate
            c = c.replace(x=jnp.where(ok, x_new, c.x), iteration=iteration)
            on = lambda c: c.replace(opt=stepper.begin(c.opt, c.x, v_new, g_new, sched))
            again = lambda c: jax.lax.cond(known, on, lambda c: c.replace(mode=jnp.asarray(Mode.FRESH)), c)
            return jax.lax.cond(going, again, lambda c: c.replace(mode=jnp.asarray(end_mode)), c)

        return jax.lax.cond(finished, finish, lambda c: c, c.replace(opt=opt))

    def round_end(c: Loop, ev: Evaluation) -> Loop:
        al = c.al
        lam = tuple(jnp.maximum(m + al.rho * g, 0.0) for m, g in zip(al.lam, (ev.g, ev.g_rms, ev.g_cell), strict=True))
        v = ev.violation()
        rho = jnp.where(v > PENALTY_PROGRESS * al.worst, jnp.minimum(al.rho * sched.penalty_growth, PENALTY_CAP), al.rho)
        r = al.round + 1
        mode = jnp.where(r < sched.al_rounds, Mode.FRESH, Mode.EXACT)
        al = Lagrangian(round=r, lam=lam, rho=rho, worst=jnp.maximum(v, 0.0))
        return c.replace(mode=mode, al=al, iteration=jnp.asarray(0))

    def exact(c: Loop, ev: Evaluation) -> Loop:
        e = jnp.where(jnp.isfinite(ev.energy), ev.energy, jnp.inf)
        v = ev.violation() if constrained else jnp.zeros_like(e)
        first, b = c.stage < 0, c.best
        better = first | _better(e, v, b.energy, b.violation, problem.slack)
        stage = c.stage + 1
        best = Best(
            x=jnp.where(better, c.x, b.x),
            energy=jnp.where(better, e, b.energy),
            violation=jnp.where(better, v, b.violation),
            stage_energy=b.stage_energy.at[stage].set(e),
            stage_violation=b.stage_violation.at[stage].set(v),
        )
        return c.replace(
            mode=jnp.where((stage < sched.stages) & (c.evaluations < sched.evaluations), Mode.FRESH, Mode.DONE),
            best=best,
            scale=jnp.where(first, jnp.maximum(e, 1.0), c.scale),
            stage=stage,
            al=c.al.replace(round=jnp.asarray(0), worst=jnp.asarray(jnp.inf)),
            iteration=jnp.asarray(0),
        )

    return {Mode.FRESH: fresh, Mode.STEP: step, Mode.ROUND_END: round_end, Mode.EXACT: exact}


def refine_program(optimizer: str, memory: int) -> Callable[[Problem, jax.Array, Schedule], RefineResult]:
    """The refinement ``(problem, z0, schedule) -> RefineResult`` for an optimizer (and
    L-BFGS memory), to compile (:func:`jaxpallet.search.programs.compiled`): one program
    for every schedule (:class:`Schedule`) and problem of one shape."""
    stepper = STEPPERS[optimizer](memory)

    def refine(problem: Problem, z0: jax.Array, sched: Schedule) -> RefineResult:
        x0 = jnp.asarray(z0)
        cap = sched.widths.shape[0]
        if problem.constrained:  # the multipliers take the constraints' shapes
            lam0 = tuple(jnp.zeros(s.shape, s.dtype) for s in jax.eval_shape(lambda z: limit_terms(problem, z, None)[1:], x0))
        else:
            lam0 = (jnp.zeros(()),) * 3
        table = _transitions(stepper, problem, sched)
        transitions = [table[m] for m in sorted(table)]  # lax.switch's branches, by each mode's index

        def body(c: Loop) -> Loop:
            w = jnp.where(c.mode == Mode.EXACT, 0.0, sched.widths[jnp.clip(c.stage, 0, cap - 1)])
            at = jnp.where(c.mode == Mode.STEP, stepper.point(c.opt, c.x), c.x)
            ev = _evaluate(problem, at, w, c.al.lam, c.al.rho, c.scale)
            c = jax.lax.switch(c.mode, transitions, c.replace(evaluations=c.evaluations + 1, memory=()), ev).replace(memory=c.memory)
            opt, memory = stepper.settle(c.opt, c.memory, sched)
            return c.replace(opt=opt, memory=memory)

        def spent(c: Loop) -> Loop:  # the budget is spent: the current iterate's exact check ends it
            over = (c.evaluations >= sched.evaluations - 1) & (c.mode != Mode.EXACT) & (c.stage >= 0)
            return c.replace(mode=jnp.where(over, Mode.EXACT, c.mode))

        inf, unset = jnp.asarray(jnp.inf, x0.dtype), jnp.full((cap + 1,), jnp.nan, x0.dtype)
        start = Loop(
            mode=jnp.asarray(Mode.EXACT),
            x=x0,
            opt=stepper.init(x0),
            iteration=jnp.asarray(0),
            stage=jnp.asarray(-1),
            scale=jnp.ones((), x0.dtype),
            al=Lagrangian(round=jnp.asarray(0), lam=lam0, rho=jnp.asarray(sched.penalty, x0.dtype), worst=inf),
            best=Best(x=x0, energy=inf, violation=inf, stage_energy=unset, stage_violation=unset),
            evaluations=jnp.asarray(0),
            memory=stepper.memory(x0),
        )
        end = jax.lax.while_loop(lambda c: c.mode != Mode.DONE, lambda c: body(spent(c)), start)
        return RefineResult(
            best=end.best.x,
            best_energy=end.best.energy,
            best_violation=end.best.violation,
            stage_energy=end.best.stage_energy,
            stage_violation=end.best.stage_violation,
            evaluations=end.evaluations,
            mismatch=getattr(end.opt, "mismatch", jnp.zeros((), x0.dtype)),
        )

    return refine


class LineSearchError(RuntimeError):
    """The refinement evaluated a trial point other than the one optax's line search asked
    for: the engine and the installed optax disagree (see :func:`check_line_search`)."""


def check_line_search(result: RefineResult) -> float:
    """The largest line-search mismatch of a refinement (of a batch of them), which must be
    0: the engine drives optax's zoom line search one evaluation at a time, reading the
    trial step size from optax's state (``_next_stepsize``, a copy of its private rule) and
    checking, after each step, that the step optax took is the one evaluated. optax's
    private line-search state is not a stable API (``pyproject.toml`` pins the versions this
    was written and tested against); a version that changes it would make the engine
    minimise with wrong values silently, so a mismatch raises :class:`LineSearchError`."""
    gap = float(np.max(np.asarray(result.mismatch))) if np.size(result.mismatch) else 0.0
    if not gap <= 0.0:  # (NaN too)
        raise LineSearchError(
            f"the refinement's line search evaluated a step size {gap:.3g} away from the one optax {optax.__version__} took: "
            "this optax is not one the engine supports (pyproject.toml pins them)"
        )
    return gap


def load_refine(name: str) -> RefineSpec:
    """The refinement schedule ``configs/refine/<name>.yaml`` (``online``: the online
    planner's; ``atlas``: an atlas node's from its neighbour; ``pallet``: a pallet's warm
    transfer)."""
    return from_config(RefineSpec, load_preset("refine", name), "refine")


def trimmed(result: RefineResult, spec: RefineSpec) -> RefineResult:
    """A result's stage arrays cut to the spec's stages + 1 (host arrays)."""
    n = spec.stages + 1
    return result.replace(
        stage_energy=np.asarray(result.stage_energy)[..., :n], stage_violation=np.asarray(result.stage_violation)[..., :n]
    )


def run_refine(spec: RefineSpec, problem: Problem, z0: jax.Array) -> tuple[RefineResult, Timing]:
    """Refine ``z0``; returns the result (host arrays) and its timing. One trajectory: it
    computes with :func:`~jaxpallet.search.problem.for_one` (the FFT synthesis at high
    orders)."""
    result, timing = run_program(refine_program, engine_settings(spec), for_one(problem), jnp.asarray(z0), schedule(spec))
    return trimmed(result, spec), timing


__all__ = [
    "LineSearchError",
    "RefineResult",
    "RefineSpec",
    "Schedule",
    "check_line_search",
    "engine_settings",
    "load_refine",
    "refine_program",
    "run_refine",
    "schedule",
    "trimmed",
]
