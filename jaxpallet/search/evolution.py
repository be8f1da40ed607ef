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
from functools import lru_cache
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import optax
from evosax.algorithms import CMA_ES, Sep_CMA_ES, SimpleGA

from jaxpallet._pytree import pytree_dataclass
from jaxpallet.search._compile import compiled, run_timed
from jaxpallet.search.problem import Problem, fitness, population_fitness, safe_fitness
from jaxpallet.search.refine import RefineSpec
from jaxpallet.spec import Choice, Maybe, Nested, Real, Text, Whole, field, invalid

STRATEGIES = ("SimpleGA", "CMA_ES", "Sep_CMA_ES", "auto_cma", "none")
STOP_REASONS = ("max_generations", "stall", "fitness_limit")


@dataclasses.dataclass(frozen=True)
class SearchSpec:
    """An evolutionary search preset. Hashable: it keys the compiled-program cache.

    Read with ``spec.from_config(SearchSpec, cfg, "search")``.

    Attributes:
      name: the preset's name (``ga_paper``, ``cma``, ...).
      strategy: one of :data:`STRATEGIES`.
      population_size, max_generations, stall_generations, function_tolerance,
        fitness_limit: as MATLAB's ga (Table 13: 50, 200, 150, 1e-6 (default), 1e-6).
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

    def check(self, prefix: str) -> None:
        """Rules between fields (``spec.from_config`` calls this last)."""
        if self.strategy == "none" and self.refine is None:
            raise invalid(prefix, self, "strategy", f"is none, so {prefix}.refine must say how to refine")

    @property
    def evolutionary(self) -> bool:
        return self.strategy != "none"

    def resolved_strategy(self, dim: int) -> str:
        """The strategy that runs for a decision dimension, with ``+optax`` for refinement."""
        name = self.strategy
        if name == "auto_cma":
            name = "CMA_ES" if dim <= self.max_full_cma_dim else "Sep_CMA_ES"
        if self.refine is None:
            return name
        return f"optax {self.refine.optimizer}" if name == "none" else f"{name} + optax {self.refine.optimizer}"


@pytree_dataclass
class SearchResult:
    """What a search returns (host arrays, from :func:`run_search`).

    best: (dim,) best decision vector found; best_fitness: its fitness (its energy, J,
    when no limit is enforced or the motion is within the limits);
    generations: generations run; evaluations: energy evaluations used;
    history: (max_generations + 1,) best energy after each generation (NaN after the stop);
    invalid: individuals whose energy was NaN or inf (given inf fitness);
    stop: index into :data:`STOP_REASONS`.
    """

    best: jax.Array
    best_fitness: jax.Array
    generations: jax.Array
    evaluations: jax.Array
    history: jax.Array
    invalid: jax.Array
    stop: jax.Array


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


def _make_strategy(spec: SearchSpec, dim: int):
    solution = jnp.zeros(dim)
    kind = spec.strategy
    if kind == "auto_cma":
        kind = "CMA_ES" if dim <= spec.max_full_cma_dim else "Sep_CMA_ES"
    if kind == "SimpleGA":
        schedule = optax.linear_schedule(
            init_value=spec.mutation_std,
            end_value=spec.mutation_std * (1.0 - spec.mutation_shrink),
            transition_steps=spec.max_generations,
        )
        strategy = SimpleGA(spec.population_size, solution, std_schedule=schedule)
        strategy.elite_ratio = spec.elite_ratio
        params = strategy.default_params.replace(crossover_rate=spec.crossover_rate)
        return strategy, params, True
    cls = {"CMA_ES": CMA_ES, "Sep_CMA_ES": Sep_CMA_ES}[kind]
    strategy = cls(spec.population_size, solution)
    params = strategy.default_params.replace(std_init=jnp.asarray(spec.init_std))
    return strategy, params, False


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


@dataclasses.dataclass(frozen=True)
class _Loop:
    """The pieces of a compiled search: ``start(problem, key, z0) -> (carry, f0)``,
    ``advance(problem, carry, z0, f0, until) -> carry`` (generations up to ``until`` or a
    stop), ``finish(carry, z0, f0) -> SearchResult``, each jitted."""

    start: Callable
    advance: Callable
    finish: Callable


@lru_cache(maxsize=64)
def _loop(spec: SearchSpec, dim: int) -> _Loop:
    strategy, params, population_based = _make_strategy(spec, dim)
    P, G = spec.population_size, spec.max_generations

    def start(problem: Problem, key: jax.Array, z0: jax.Array) -> tuple[Generation, jax.Array]:
        key, k_pop, k_init = jax.random.split(key, 3)
        # The start's own energy is a candidate for a distribution-based strategy; a
        # population-based one evaluates the start as member 0 and archives it itself.
        f0 = jnp.asarray(jnp.inf) if population_based else safe_fitness(fitness(problem, z0))[0]
        if population_based:
            noise = spec.init_std * jax.random.normal(k_pop, (P, dim))
            pop0 = (z0[None, :] + noise).at[0].set(z0)  # the centre itself is a member
            fit0, valid0 = population_fitness(problem, pop0)
            state = strategy.init(k_init, pop0, fit0, params)  # seeds the archive from pop0
            used0, invalid0 = P, jnp.sum(~valid0)
        else:
            state = strategy.init(k_init, z0, params)
            used0, invalid0 = 1, jnp.asarray(0)
        carry = Generation(
            state=state,
            key=key,
            generation=jnp.asarray(0),
            last_improvement=jnp.asarray(0),
            history=jnp.full((G + 1,), jnp.nan),
            evaluations=jnp.asarray(used0),
            invalid=invalid0,
        )
        return carry.replace(history=carry.history.at[0].set(_best(carry, z0, f0)[1])), f0

    def advance(problem: Problem, carry: Generation, z0: jax.Array, f0: jax.Array, until: jax.Array) -> Generation:
        def cond(c: Generation):
            best = _best(c, z0, f0)[1]
            going = (c.generation < G) & (best > spec.fitness_limit) & (c.generation - c.last_improvement < spec.stall_generations)
            return going & (c.generation < until)

        def body(c: Generation) -> Generation:
            key, k_ask, k_tell = jax.random.split(c.key, 3)
            best_before = _best(c, z0, f0)[1]
            pop, state = strategy.ask(k_ask, c.state, params)
            fit, valid = population_fitness(problem, pop)
            state, _ = strategy.tell(k_tell, pop, fit, state, params)
            gen = c.generation + 1
            improved = jnp.min(fit) < best_before - spec.function_tolerance * jnp.abs(best_before)
            c = c.replace(
                state=state,
                key=key,
                generation=gen,
                last_improvement=jnp.where(improved, gen, c.last_improvement),
                evaluations=c.evaluations + P,
                invalid=c.invalid + jnp.sum(~valid),
            )
            return c.replace(history=c.history.at[gen].set(_best(c, z0, f0)[1]))

        return jax.lax.while_loop(cond, body, carry)

    def finish(c: Generation, z0: jax.Array, f0: jax.Array) -> SearchResult:
        best_z, best = _best(c, z0, f0)
        stall = c.generation - c.last_improvement >= spec.stall_generations
        stop = jnp.where(best <= spec.fitness_limit, 2, jnp.where(stall, 1, 0))
        return SearchResult(
            best=best_z,
            best_fitness=best,
            generations=c.generation,
            evaluations=c.evaluations,
            history=c.history,
            invalid=c.invalid,
            stop=stop,
        )

    return _Loop(start=jax.jit(start), advance=jax.jit(advance), finish=jax.jit(finish))


@lru_cache(maxsize=64)
def compiled_search(spec: SearchSpec, dim: int) -> Callable[[Problem, jax.Array, jax.Array], SearchResult]:
    """The jitted whole-run function ``(problem, key, z0) -> SearchResult`` for a spec:
    one ``while_loop`` over the generations. Cached per (spec, dim); jit caches per
    problem shapes on top."""
    loop = _loop(spec, dim)

    def run(problem: Problem, key: jax.Array, z0: jax.Array) -> SearchResult:
        carry, f0 = loop.start(problem, key, z0)
        return loop.finish(loop.advance(problem, carry, z0, f0, jnp.asarray(spec.max_generations)), z0, f0)

    return jax.jit(run)


def run_search(spec: SearchSpec, problem: Problem, z0: jax.Array, seed: int, label: str = "") -> tuple[SearchResult, dict[str, float]]:
    """Run a search from ``z0``; returns the result (host arrays) and timings.

    The compiled executable is kept per (spec, shapes of the problem): ``compile_s`` is 0
    when it already existed, ``run_s`` is the compiled run alone. With
    ``spec.progress_every``, the loop runs in compiled segments of that many generations
    and the progress is printed between them (no callback from inside the program, so
    the program can be kept in the persistent compilation cache).
    """
    key = jax.random.key(seed)
    if not spec.progress_every:
        executable, compile_s = compiled(
            (spec, problem.dim), compiled_search(spec, problem.dim), problem, key, z0, allow_rank_promotion=True
        )
        result, run_s = run_timed(executable, problem, key, z0)
        return result, {"compile_s": compile_s, "run_s": run_s}
    loop = _loop(spec, problem.dim)
    start, c0 = compiled(("start", spec, problem.dim), loop.start, problem, key, z0, allow_rank_promotion=True)
    PROGRESS.start(label or spec.name, spec.max_generations)
    t0 = time.perf_counter()
    carry, f0 = start(problem, key, z0)
    paused = time.perf_counter()
    advance, c1 = compiled(("advance", spec, problem.dim), loop.advance, problem, carry, z0, f0, jnp.asarray(0), allow_rank_promotion=True)
    finish, c2 = compiled(("finish", spec, problem.dim), loop.finish, carry, z0, f0, allow_rank_promotion=True)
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
    return result, {"compile_s": c0 + c1 + c2, "run_s": time.perf_counter() - t0}
