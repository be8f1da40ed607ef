"""Evolutionary search over the Fourier family with evosax, compiled whole.

A search is configured by a :class:`SearchSpec` (``configs/search/*.yaml``). The run is one
``jax.lax.while_loop`` over generations (ask → population energy → tell), stopping at the
generation limit, at a stall (the best energy improved by no more than
``function_tolerance`` relative over ``stall_generations`` generations) or at
``fitness_limit`` (the paper's Table 13 settings). The compiled program is cached per
(spec, decision dimension, problem shapes): seeds, orders within a bucket and robot
parameters change no shape and so never recompile.

Strategies (evosax): ``SimpleGA`` (the paper's GA stand-in), ``CMA_ES``, ``Sep_CMA_ES``,
and ``auto_cma`` (full CMA-ES up to ``max_full_cma_dim`` dimensions, separable above), or
``none``. A spec may add a gradient refinement (:mod:`jaxpallet.refine`) after the
evolutionary stage: ``hybrid`` presets do both, ``gradient`` presets only the refinement
(:mod:`jaxpallet.search.method` runs the stages in turn).

The loop carries a :class:`Generation` (a pytree dataclass, changed with ``.replace``); the
best solution so far is the evosax state's own archive (``best_solution``, ``best_fitness``),
never tracked a second time.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import optax
from evosax.algorithms import CMA_ES, Sep_CMA_ES, SimpleGA

from jaxpallet._pytree import pytree_dataclass
from jaxpallet.records import StopReason, Timing
from jaxpallet.search.layout import DEFAULT_LAYOUT, PopulationLayout
from jaxpallet.search.objective import fitness, for_population, population_fitness, safe_fitness
from jaxpallet.search.problem import Problem
from jaxpallet.search.programs import compiled, run_program
from jaxpallet.search.refine import RefineSpec
from jaxpallet.spec import Choice, Items, Maybe, Nested, Real, Text, Whole, field, invalid

STRATEGIES = ("SimpleGA", "CMA_ES", "Sep_CMA_ES", "auto_cma", "none")
STOPS = (StopReason.MAX_GENERATIONS, StopReason.STALL, StopReason.FITNESS_LIMIT)
"""How a compiled search stopped: its ``stop`` code indexes this (0, 1, 2)."""


@dataclasses.dataclass(frozen=True)
class SearchSpec:
    """An evolutionary search preset. Hashable: it keys the compiled-program cache.

    Read with ``spec.from_config(SearchSpec, cfg, "search")``.

    Attributes:
      name: the preset's name (``ga_paper``, ``cma``, ...).
      strategy: one of :data:`STRATEGIES`.
      population_size: individuals per generation (Table 13: 50).
      max_generations, stall_generations, function_tolerance, fitness_limit: the stops, as
        MATLAB's ga (Table 13: 200, 150, 1e-6 (default), 1e-6).
      init: centre of the initial population: ``poly345`` (the 3-4-5 path's least-squares
        fit) or ``particular`` (z = 0, the minimum-norm motion).
      init_std: spread of the initial population around the centre (GA), or CMA's σ0,
        in units of the scaled decision vector.
      mutation_std, mutation_shrink: GA Gaussian mutation, shrinking linearly by the
        fraction ``mutation_shrink`` over ``max_generations`` (MATLAB's Shrink = 1).
      crossover_rate, elite_ratio: GA uniform crossover and parent pool.
      max_full_cma_dim: ``auto_cma`` switches to Sep-CMA-ES above this dimension.
      progress_every: report progress every this many generations (0: never).
      refine: gradient refinement run after the evolutionary stage (or alone when
        ``strategy`` is ``none``), or None.
      portfolio: searches run first, each from the start on its own; the best answer (by
        the exact fitness on the problem's grid) is where this search's own stages start
        (:mod:`jaxpallet.search.method`). None: no portfolio.
      min_samples, samples_per_harmonic: run this search on a coarser midpoint grid,
        max(min_samples, samples_per_harmonic x M_b) cells (never more than the problem's
        own); None: on the problem's grid.
      order: run this search at order min(order, M) and embed its answer exactly into M
        (a coarse-to-fine start); None: at M.
      min_dim, max_dim: in a portfolio, this member runs only for decision dimensions in
        [min_dim, max_dim] (None: no bound).
    """

    SETTING = "search setting"

    name: str = field(rule=Text())
    strategy: str = field(rule=Choice(STRATEGIES))
    population_size: int = field(50, rule=Whole(min=2))
    max_generations: int = field(200, rule=Whole(min=1))
    stall_generations: int = field(150, rule=Whole(min=1))
    function_tolerance: float = field(1e-6, rule=Real(min=0.0))
    fitness_limit: float = field(1e-6, rule=Real())
    init: str = field("poly345", rule=Choice(("poly345", "particular")))
    init_std: float = field(0.05, rule=Real(min=0.0))
    mutation_std: float = field(0.05, rule=Real(min=0.0))
    mutation_shrink: float = field(1.0, rule=Real(min=0.0, max=1.0))
    crossover_rate: float = field(0.8, rule=Real(min=0.0, max=1.0))
    elite_ratio: float = field(0.5, rule=Real(min=0.0, max=1.0))
    max_full_cma_dim: int = field(400, rule=Whole(min=1))
    progress_every: int = field(10, rule=Whole(min=0))
    refine: RefineSpec | None = field(None, rule=Maybe(Nested(RefineSpec)))
    portfolio: tuple[SearchSpec, ...] | None = field(None, rule=Maybe(Items(Nested())), added="0.2.0")
    min_samples: int | None = field(None, rule=Maybe(Whole(min=8)), added="0.2.0")
    samples_per_harmonic: int = field(4, rule=Whole(min=1), added="0.2.0")
    order: int | None = field(None, rule=Maybe(Whole(min=3)), added="0.2.0")
    min_dim: int | None = field(None, rule=Maybe(Whole(min=1)), added="0.2.0")
    max_dim: int | None = field(None, rule=Maybe(Whole(min=1)), added="0.2.0")

    def check(self, prefix: str) -> None:
        """Rules between fields (``spec.from_config`` calls this last)."""
        if self.strategy == "none" and self.refine is None and self.portfolio is None:
            raise invalid(prefix, self, "strategy", f"is none, so {prefix}.refine (or {prefix}.portfolio) must say how to search")

    def quiet(self) -> SearchSpec:
        """This search with no progress lines (its portfolio's members too)."""
        members = None if self.portfolio is None else tuple(m.quiet() for m in self.portfolio)
        return dataclasses.replace(self, progress_every=0, portfolio=members)

    def runs_at(self, dim: int) -> bool:
        """Whether this search runs at a decision dimension (``min_dim``, ``max_dim``)."""
        return (self.min_dim is None or dim >= self.min_dim) and (self.max_dim is None or dim <= self.max_dim)

    def grid_for(self, bucket: int, samples: int) -> int:
        """The midpoint cells this search runs on, for a problem of bucket order ``bucket``
        on ``samples`` cells."""
        if self.min_samples is None:
            return samples
        return min(samples, max(self.min_samples, self.samples_per_harmonic * bucket))

    @property
    def evolutionary(self) -> bool:
        return self.strategy != "none"

    def strategy_for(self, dim: int) -> str:
        """The evolutionary strategy that runs for a decision dimension (``auto_cma``
        resolved to ``CMA_ES`` or ``Sep_CMA_ES``; ``none``: no evolutionary stage)."""
        if self.strategy == "auto_cma":
            return "CMA_ES" if dim <= self.max_full_cma_dim else "Sep_CMA_ES"
        return self.strategy

    def resolved_strategy(self, dim: int) -> str:
        """What runs for a decision dimension, e.g. ``CMA_ES + optax lbfgs``, or for a
        portfolio ``best of (optax lbfgs | CMA_ES + optax lbfgs) + optax lbfgs``."""
        if self.order is not None:  # it runs at its own order (rest to rest: 2M - 5 free values per joint)
            dim = min(dim, 3 * (2 * self.order - 5))
        name = self.strategy_for(dim)
        stages = [] if name == "none" else [name]
        if self.refine is not None:
            stages.append(f"optax {self.refine.optimizer}")
        if self.portfolio:
            members = [m.resolved_strategy(dim) for m in self.portfolio if m.runs_at(dim)]
            stages.insert(0, members[0] if len(members) == 1 else f"best of ({' | '.join(members)})")
        text = " + ".join(stages)
        return text if self.order is None else f"[at M = {self.order}: {text}]"


@pytree_dataclass
class SearchResult:
    """What a search returns (host arrays, from :func:`run_search`).

    best: (dim,) best decision vector found; best_fitness: its fitness (its energy, J,
    when no limit is enforced or the motion is within the limits);
    generations: generations run; evaluations: energy evaluations used;
    history: (max_generations + 1,) best energy after each generation (NaN after the stop);
    invalid: individuals whose energy was NaN or inf (given inf fitness);
    stop: the code of how it stopped (:data:`STOPS`; :attr:`stop_reason` says it).
    """

    best: jax.Array
    best_fitness: jax.Array
    generations: jax.Array
    evaluations: jax.Array
    history: jax.Array
    invalid: jax.Array
    stop: jax.Array

    @property
    def stop_reason(self) -> StopReason:
        return STOPS[int(self.stop)]


# ----------------------------------------------------------------------------- progress


class _Progress:
    """Where the compiled loop's progress callback prints. The label and timing live on the
    Python side, so changing them between runs recompiles nothing."""

    def __init__(self) -> None:
        self.label = ""
        self.total = 0
        self.started = time.perf_counter()
        self.sink: Callable[[str], None] = lambda line: print(line, file=sys.stderr, flush=True)

    def start(self, label: str, total: int) -> None:
        self.label, self.total, self.started = label, total, time.perf_counter()

    def __call__(self, generation, best) -> None:
        g = int(generation)
        elapsed = time.perf_counter() - self.started
        eta = elapsed / max(g, 1) * max(self.total - g, 0)
        self.sink(
            f"  {self.label}: generation {g:4d}/{self.total}  best {float(best):9.3f} J  {elapsed:6.1f} s  (at most {eta:5.0f} s left)"
        )


PROGRESS = _Progress()


# ----------------------------------------------------------------------------- strategies


@dataclasses.dataclass(frozen=True)
class Strategy:
    """An evosax strategy and its parameters, built once from a :class:`SearchSpec`;
    ``population_based``: it is initialised from an evaluated population (SimpleGA), not
    from a mean (CMA-ES)."""

    algorithm: Any
    params: Any
    population_based: bool


def _simple_ga(spec: SearchSpec, dim: int) -> Strategy:
    schedule = optax.linear_schedule(
        init_value=spec.mutation_std,
        end_value=spec.mutation_std * (1.0 - spec.mutation_shrink),
        transition_steps=spec.max_generations,
    )
    algorithm = SimpleGA(spec.population_size, jnp.zeros(dim), std_schedule=schedule)
    algorithm.elite_ratio = spec.elite_ratio
    return Strategy(algorithm, algorithm.default_params.replace(crossover_rate=spec.crossover_rate), True)


def _cma(cls: type) -> Callable[[SearchSpec, int], Strategy]:
    def build(spec: SearchSpec, dim: int) -> Strategy:
        algorithm = cls(spec.population_size, jnp.zeros(dim))
        return Strategy(algorithm, algorithm.default_params.replace(std_init=jnp.asarray(spec.init_std)), False)

    return build


BUILDERS: dict[str, Callable[[SearchSpec, int], Strategy]] = {
    "SimpleGA": _simple_ga,
    "CMA_ES": _cma(CMA_ES),
    "Sep_CMA_ES": _cma(Sep_CMA_ES),
}
"""The evolutionary strategy of each name (:meth:`SearchSpec.strategy_for`)."""


def make_strategy(spec: SearchSpec, dim: int) -> Strategy:
    """The :class:`Strategy` a spec runs at a decision dimension."""
    return BUILDERS[spec.strategy_for(dim)](spec, dim)


@pytree_dataclass
class Generation:
    """The loop state of a compiled search, after ``generation`` generations.

    state: the evosax strategy state (its archive holds the best solution so far);
    key: the PRNG key; generation: generations run; last_improvement: the generation of
    the last improvement by more than ``function_tolerance`` (for the stall test);
    history: best energy after each generation; evaluations: energy evaluations used;
    invalid: individuals whose energy was NaN or inf.
    """

    state: Any
    key: jax.Array
    generation: jax.Array
    last_improvement: jax.Array
    history: jax.Array
    evaluations: jax.Array
    invalid: jax.Array


def _best(carry: Generation, z0: jax.Array, f0: jax.Array) -> tuple[jax.Array, jax.Array]:
    """The best (solution, energy) so far: the strategy's archive, or the start (z0, f0)
    when nothing the strategy evaluated is strictly better."""
    better = carry.state.best_fitness < f0
    return jnp.where(better, carry.state.best_solution, z0), jnp.where(better, carry.state.best_fitness, f0)


def start_program(spec: SearchSpec, dim: int, layout: PopulationLayout = DEFAULT_LAYOUT) -> Callable:
    """``(problem, key, z0) -> (carry, f0)``: the first population, evaluated, and the
    start's own fitness (a candidate for a distribution-based strategy; a population-based
    one evaluates the start as member 0 and archives it itself)."""
    strategy = make_strategy(spec, dim)
    P, G = spec.population_size, spec.max_generations

    def start(problem: Problem, key: jax.Array, z0: jax.Array) -> tuple[Generation, jax.Array]:
        key, k_pop, k_init = jax.random.split(key, 3)
        if strategy.population_based:
            f0 = jnp.asarray(jnp.inf)
            pop0 = (z0[None, :] + spec.init_std * jax.random.normal(k_pop, (P, dim))).at[0].set(z0)  # the centre is a member
            fit0, valid0 = population_fitness(problem, pop0, layout)
            state = strategy.algorithm.init(k_init, pop0, fit0, strategy.params)  # seeds the archive from pop0
            used0, invalid0 = P, jnp.sum(~valid0)
        else:
            f0 = safe_fitness(fitness(problem, z0))[0]
            state = strategy.algorithm.init(k_init, z0, strategy.params)
            used0, invalid0 = 1, jnp.asarray(0)
        history = jnp.full((G + 1,), jnp.nan)
        carry = Generation(state, key, jnp.asarray(0), jnp.asarray(0), history, jnp.asarray(used0), invalid0)
        return carry.replace(history=history.at[0].set(_best(carry, z0, f0)[1])), f0

    return start


def advance_program(spec: SearchSpec, dim: int, layout: PopulationLayout = DEFAULT_LAYOUT) -> Callable:
    """``(problem, carry, z0, f0, until) -> carry``: generations up to ``until`` or a stop
    (the generation limit, a stall, the fitness limit), one ``while_loop``."""
    strategy = make_strategy(spec, dim)
    algorithm, params = strategy.algorithm, strategy.params

    def advance(problem: Problem, carry: Generation, z0: jax.Array, f0: jax.Array, until: jax.Array) -> Generation:
        def cond(c: Generation):
            best = _best(c, z0, f0)[1]
            going = (c.generation < spec.max_generations) & (best > spec.fitness_limit)
            return going & (c.generation - c.last_improvement < spec.stall_generations) & (c.generation < until)

        def body(c: Generation) -> Generation:
            key, k_ask, k_tell = jax.random.split(c.key, 3)
            best_before = _best(c, z0, f0)[1]
            pop, state = algorithm.ask(k_ask, c.state, params)
            fit, valid = population_fitness(problem, pop, layout)
            state, _ = algorithm.tell(k_tell, pop, fit, state, params)
            gen = c.generation + 1
            improved = jnp.min(fit) < best_before - spec.function_tolerance * jnp.abs(best_before)
            c = c.replace(
                state=state,
                key=key,
                generation=gen,
                last_improvement=jnp.where(improved, gen, c.last_improvement),
                evaluations=c.evaluations + spec.population_size,
                invalid=c.invalid + jnp.sum(~valid),
            )
            return c.replace(history=c.history.at[gen].set(_best(c, z0, f0)[1]))

        return jax.lax.while_loop(cond, body, carry)

    return advance


def finish_program(spec: SearchSpec, dim: int, layout: PopulationLayout = DEFAULT_LAYOUT) -> Callable:
    """``(carry, z0, f0) -> SearchResult``: the best found and how the search stopped."""

    def finish(c: Generation, z0: jax.Array, f0: jax.Array) -> SearchResult:
        best_z, best = _best(c, z0, f0)
        stall = c.generation - c.last_improvement >= spec.stall_generations
        stop = jnp.where(best <= spec.fitness_limit, STOPS.index(StopReason.FITNESS_LIMIT), jnp.where(stall, 1, 0))
        return SearchResult(best_z, best, c.generation, c.evaluations, c.history, c.invalid, stop)

    return finish


def search_program(
    spec: SearchSpec, dim: int, layout: PopulationLayout = DEFAULT_LAYOUT
) -> Callable[[Problem, jax.Array, jax.Array], SearchResult]:
    """The whole search ``(problem, key, z0) -> SearchResult``: start, every generation
    (one ``while_loop``), finish; populations evaluated as ``layout`` says."""
    start, advance, finish = start_program(spec, dim, layout), advance_program(spec, dim, layout), finish_program(spec, dim)

    def run(problem: Problem, key: jax.Array, z0: jax.Array) -> SearchResult:
        carry, f0 = start(problem, key, z0)
        return finish(advance(problem, carry, z0, f0, jnp.asarray(spec.max_generations)), z0, f0)

    return run


def run_search(
    spec: SearchSpec, problem: Problem, z0: jax.Array, seed: int, label: str = "", layout: PopulationLayout = DEFAULT_LAYOUT
) -> tuple[SearchResult, Timing]:
    """Run a search from ``z0``; returns the result (host arrays) and its timing.

    The compiled programs are kept per (spec, shapes of the problem); ``run_s`` is the
    compiled run alone. The population is ranked in ``layout.precision`` (float32 by
    default); the best individual's fitness is then the float64 one (its ``history`` stays
    the ranking's). With
    ``spec.progress_every``, the loop runs in compiled segments of that many generations
    and the progress is printed between them (no callback from inside the program, so
    the program can be kept in the persistent compilation cache).
    """
    result, timing = _run_search(spec, problem, z0, seed, label, layout)
    if layout.precision != "float64":  # the population was ranked in float32: the best's own fitness in float64
        result = result.replace(best_fitness=np.asarray(fitness(problem, jnp.asarray(result.best))))
    return result, timing


def _run_search(
    spec: SearchSpec, problem: Problem, z0: jax.Array, seed: int, label: str, layout: PopulationLayout
) -> tuple[SearchResult, Timing]:
    key, settings, problem = jax.random.key(seed), (spec, problem.dim, layout), for_population(problem, layout)
    if not spec.progress_every:
        return run_program(search_program, settings, problem, key, z0, rank_promotion=True)
    start = compiled(start_program, settings, problem, key, z0, rank_promotion=True)
    PROGRESS.start(label or spec.name, spec.max_generations)
    t0 = time.perf_counter()
    carry, f0 = start(problem, key, z0)
    paused = time.perf_counter()
    advance = compiled(advance_program, settings, problem, carry, z0, f0, jnp.asarray(0), rank_promotion=True)
    finish = compiled(finish_program, settings, carry, z0, f0, rank_promotion=True)
    t0 += time.perf_counter() - paused  # compiling is not running
    generation = 0
    while generation < spec.max_generations:
        carry = advance(problem, carry, z0, f0, jnp.asarray(generation + spec.progress_every))
        reached = int(carry.generation)
        if reached < generation + spec.progress_every:  # stopped early (stall or fitness limit)
            break
        generation = reached
        PROGRESS(generation, float(carry.history[generation]))
    result = jax.tree_util.tree_map(np.asarray, jax.block_until_ready(finish(carry, z0, f0)))
    return result, Timing(run_s=time.perf_counter() - t0)
