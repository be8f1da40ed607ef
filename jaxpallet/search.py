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
evolutionary stage: ``hybrid`` presets do both, ``gradient`` presets only the refinement.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from collections.abc import Callable, Mapping
from functools import lru_cache
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import optax
from evosax.algorithms import CMA_ES, Sep_CMA_ES, SimpleGA

from jaxpallet._compile import compiled, run_timed
from jaxpallet._pytree import pytree_dataclass
from jaxpallet.configs import reject_unknown_keys
from jaxpallet.errors import ConfigError
from jaxpallet.evaluator import Problem, population_fitness, safe_fitness, total_energy
from jaxpallet.refine import RefineSpec, run_refine

STRATEGIES = ("SimpleGA", "CMA_ES", "Sep_CMA_ES", "auto_cma", "none")
STOP_REASONS = ("max_generations", "stall", "fitness_limit")


@dataclasses.dataclass(frozen=True)
class SearchSpec:
    """An evolutionary search preset. Hashable: it keys the compiled-program cache.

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

    name: str
    strategy: str
    population_size: int = 50
    max_generations: int = 200
    stall_generations: int = 150
    function_tolerance: float = 1e-6
    fitness_limit: float = 1e-6
    init: str = "poly345"
    init_std: float = 0.05
    mutation_std: float = 0.05
    mutation_shrink: float = 1.0
    crossover_rate: float = 0.8
    elite_ratio: float = 0.5
    max_full_cma_dim: int = 400
    progress_every: int = 10
    refine: RefineSpec | None = None

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any]) -> SearchSpec:
        """Build and check a spec; a bad value raises ConfigError naming ``search.<key>``."""
        reject_unknown_keys(cls, cfg, "search", "search setting")
        kw = dict(cfg)
        if kw.get("refine") is not None:
            kw["refine"] = RefineSpec.from_config(kw["refine"])
        spec = cls(**kw)
        spec.check()
        return spec

    @property
    def evolutionary(self) -> bool:
        return self.strategy != "none"

    def check(self) -> None:
        def bad(key, why):
            raise ConfigError(f"search.{key} = {getattr(self, key)!r} {why}")

        if self.strategy not in STRATEGIES:
            bad("strategy", f"must be one of {', '.join(STRATEGIES)}")
        for key in ("population_size", "max_generations", "stall_generations"):
            value = getattr(self, key)
            if not isinstance(value, int | np.integer) or value < (2 if key == "population_size" else 1):
                bad(key, "must be a whole number >= " + ("2" if key == "population_size" else "1"))
        for key in ("function_tolerance", "init_std", "mutation_std"):
            if not np.isfinite(getattr(self, key)) or getattr(self, key) < 0:
                bad(key, "must be a finite number >= 0")
        for key in ("mutation_shrink", "crossover_rate", "elite_ratio"):
            if not 0.0 <= getattr(self, key) <= 1.0:
                bad(key, "must be in [0, 1]")
        if self.init not in ("poly345", "particular"):
            bad("init", "must be poly345 or particular")
        if self.strategy == "none" and self.refine is None:
            bad("strategy", "is none, so search.refine must say how to refine")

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
    """What a search returns (device arrays; see :meth:`to_host`).

    best: (dim,) best decision vector found; best_fitness: its energy, J;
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


@lru_cache(maxsize=64)
def compiled_search(spec: SearchSpec, dim: int) -> Callable[[Problem, jax.Array, jax.Array], SearchResult]:
    """The jitted whole-run function ``(problem, key, z0) -> SearchResult`` for a spec.

    Cached per (spec, dim); jit caches per problem shapes on top.
    """
    strategy, params, population_based = _make_strategy(spec, dim)
    P, G = spec.population_size, spec.max_generations

    def run(problem: Problem, key: jax.Array, z0: jax.Array) -> SearchResult:
        fitness_fn = lambda pop: population_fitness(problem, pop)
        key, k_pop, k_init = jax.random.split(key, 3)
        f0, _ = safe_fitness(total_energy(problem, z0))
        if population_based:
            noise = spec.init_std * jax.random.normal(k_pop, (P, dim))
            pop0 = (z0[None, :] + noise).at[0].set(z0)  # the centre itself is a member
            fit0, valid0 = fitness_fn(pop0)
            state = strategy.init(k_init, pop0, fit0, params)
            best0, i0 = jnp.min(fit0), jnp.argmin(fit0)
            best_z0, used0, invalid0 = pop0[i0], P, jnp.sum(~valid0)
        else:
            state = strategy.init(k_init, z0, params)
            best0, best_z0, used0, invalid0 = f0, z0, 1, jnp.asarray(0)
        history0 = jnp.full((G + 1,), jnp.nan).at[0].set(best0)

        def cond(carry):
            _, _, gen, best, _, last, _, _, _ = carry
            return (gen < G) & (best > spec.fitness_limit) & (gen - last < spec.stall_generations)

        def body(carry):
            state, key, gen, best, best_z, last, history, used, invalid = carry
            key, k_ask, k_tell = jax.random.split(key, 3)
            pop, state = strategy.ask(k_ask, state, params)
            fit, valid = fitness_fn(pop)
            state, _ = strategy.tell(k_tell, pop, fit, state, params)
            i = jnp.argmin(fit)
            improved = fit[i] < best - spec.function_tolerance * jnp.abs(best)
            better = fit[i] < best
            best_z = jnp.where(better, pop[i], best_z)
            best = jnp.minimum(best, fit[i])
            gen = gen + 1
            last = jnp.where(improved, gen, last)
            if spec.progress_every:
                jax.lax.cond(gen % spec.progress_every == 0, lambda: jax.debug.callback(PROGRESS, gen, best), lambda: None)
            return state, key, gen, best, best_z, last, history.at[gen].set(best), used + P, invalid + jnp.sum(~valid)

        carry = (state, key, jnp.asarray(0), best0, best_z0, jnp.asarray(0), history0, jnp.asarray(used0), invalid0)
        _, _, gen, best, best_z, last, history, used, invalid = jax.lax.while_loop(cond, body, carry)
        stop = jnp.where(best <= spec.fitness_limit, 2, jnp.where(gen - last >= spec.stall_generations, 1, 0))
        return SearchResult(best=best_z, best_fitness=best, generations=gen, evaluations=used, history=history, invalid=invalid, stop=stop)

    return jax.jit(run)


def run_search(spec: SearchSpec, problem: Problem, z0: jax.Array, seed: int, label: str = "") -> tuple[SearchResult, dict[str, float]]:
    """Run a search from ``z0``; returns the result (host arrays) and timings.

    The compiled executable is kept per (spec, shapes of the problem): ``compile_s`` is 0
    when it already existed, ``run_s`` is the compiled run alone.
    """
    key = jax.random.key(seed)
    executable, compile_s = compiled((spec, problem.dim), compiled_search(spec, problem.dim), problem, key, z0, allow_rank_promotion=True)
    PROGRESS.start(label or spec.name, spec.max_generations)
    result, run_s = run_timed(executable, problem, key, z0)
    return result, {"compile_s": compile_s, "run_s": run_s}


def run_method(spec: SearchSpec, problem: Problem, z0: jax.Array, seed: int, label: str = "") -> tuple[np.ndarray, dict[str, Any]]:
    """The evolutionary stage (if any), then the refinement (if any), from ``z0``.

    Returns the best decision vector and what to record: evaluations, generations, stop
    reason, best-energy history, refinement stage energies, compile and run times. Each
    stage starts from the last and never ends worse (the start is always a candidate),
    so the result's exact energy is at most that of ``z0``.
    """
    z = jnp.asarray(z0)
    info: dict[str, Any] = {"evaluations": 0, "generations": 0, "invalid": 0, "time": {"compile_s": 0.0, "run_s": 0.0}}
    if spec.evolutionary:
        result, timing = run_search(spec, problem, z, seed, label=label)
        z = jnp.asarray(result.best)
        history = np.asarray(result.history)
        info.update(
            evaluations=int(result.evaluations),
            generations=int(result.generations),
            invalid=int(result.invalid),
            stop_reason=STOP_REASONS[int(result.stop)],
            history=history[np.isfinite(history)].tolist(),
        )
        for k in ("compile_s", "run_s"):
            info["time"][k] += timing[k]
    if spec.refine is not None:
        result, timing = run_refine(spec.refine, problem, z)
        z = jnp.asarray(result.best)
        info["evaluations"] += int(result.evaluations)
        info["refine_stage_energy"] = np.asarray(result.stage_energy).tolist()
        for k in ("compile_s", "run_s"):
            info["time"][k] += timing[k]
    return np.asarray(z), info
