"""A search method in full: the evolutionary stage (if any), then the refinement (if any),
for one problem or for a batch of problems of the same shapes in one compiled program."""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet.records import SearchInfo, StopReason, Timing
from jaxpallet.search.evolution import SearchResult, SearchSpec, run_search, search_program
from jaxpallet.search.layout import DEFAULT_LAYOUT, PopulationLayout
from jaxpallet.search.objective import INFEASIBLE, fitness, for_population
from jaxpallet.search.problem import Problem, at_order, carried, for_one, resampled
from jaxpallet.search.programs import in_parallel, prefetch, run_program
from jaxpallet.search.refine import RefineResult, check_line_search, engine_settings, refine_program, run_refine, schedule, trimmed


@dataclasses.dataclass(frozen=True)
class Searched:
    """What a search method gives: the best decision vector, what the search did and the
    time it took; ``fitness``: its exact fitness on the grid of ``samples`` cells its last
    stage ran on (None: not known)."""

    z: np.ndarray
    info: SearchInfo
    time: Timing
    fitness: float | None = None
    samples: int | None = None


def search_info(result: SearchResult) -> SearchInfo:
    """What an evolutionary stage did."""
    history = np.asarray(result.history)
    return SearchInfo(
        evaluations=int(result.evaluations),
        generations=int(result.generations),
        invalid=int(result.invalid),
        stop=result.stop_reason,
        history=tuple(float(h) if h < INFEASIBLE else None for h in history[np.isfinite(history)]),
    )


def refine_info(result: RefineResult, constrained: bool) -> SearchInfo:
    """What a refinement did (its line search checked: :func:`~jaxpallet.search.refine.check_line_search`)."""
    return SearchInfo(
        line_search_mismatch=check_line_search(result),
        evaluations=int(result.evaluations),
        stop=StopReason.REFINED,
        refine_stage_energy=tuple(np.asarray(result.stage_energy).tolist()),
        refine_stage_violation=tuple(np.asarray(result.stage_violation).tolist()) if constrained else None,
    )


def _lower_order(spec: SearchSpec, problem: Problem, z0: jax.Array, seed: int, label: str, layout: PopulationLayout) -> Searched:
    """``spec`` run at its lower order (``spec.order``), its answer embedded exactly into
    the problem's order (the start projected down first)."""
    low = at_order(problem, spec.order)
    found = run_method(dataclasses.replace(spec, order=None), low, carried(problem, z0, low), seed, label, layout)
    return Searched(np.asarray(carried(low, found.z, problem)), found.info, found.time)


def _portfolio(spec: SearchSpec, problem: Problem, z0: jax.Array, seed: int, label: str, layout: PopulationLayout) -> Searched:
    """Every portfolio member that runs at this dimension, each from ``z0``, side by side
    on the machine's cores: the best answer by the exact fitness (the first among equals)
    on the grid the members ran on (or, when they ran on different grids, on the
    problem's), with the evaluations and run times of all of them."""
    members = [m for m in spec.portfolio if m.runs_at(problem.free_dim)]  # by the order's own dimension, not its bucket's
    found = in_parallel([functools.partial(run_method, m, problem, z0, seed, label, layout) for m in members])
    grids = {f.samples for f in found}
    if len(grids) == 1 and None not in grids and all(f.fitness is not None for f in found):
        scores = [f.fitness for f in found]
    else:
        scores = [float(fitness(problem, jnp.asarray(f.z))) for f in found]
    i = min(range(len(found)), key=lambda k: (scores[k], k))
    evaluations = sum(f.info.evaluations for f in found)
    timing = functools.reduce(lambda a, b: a + b, (f.time for f in found))
    best = found[i]
    return Searched(
        best.z,
        dataclasses.replace(best.info, evaluations=evaluations, portfolio_choice=members[i].name),
        timing,
        best.fitness,
        best.samples,
    )


def _refined_fitness(result: RefineResult, problem: Problem) -> float:
    """A refinement's answer's exact fitness (:func:`~jaxpallet.search.objective.fitness`)
    from what the refinement measured."""
    e, v = float(result.best_energy), float(result.best_violation)
    if not problem.constrained or v <= float(problem.slack):
        return e
    return INFEASIBLE * (1.0 + v)


def run_method(
    spec: SearchSpec, problem: Problem, z0: jax.Array, seed: int, label: str = "", layout: PopulationLayout = DEFAULT_LAYOUT
) -> Searched:
    """The search a spec describes, from ``z0``: its portfolio (if any: the best of its
    members' answers), then its evolutionary stage (if any, its populations evaluated as
    ``layout`` says), then its refinement (if any), on its own grid (``min_samples``) and at
    its own order (``order``).

    Each stage starts from the last and never ends worse (the start is always a
    candidate), so the answer's exact fitness on the search's grid is at most that of
    ``z0``.
    """
    if spec.order is not None and spec.order < problem.order:
        return _lower_order(spec, problem, z0, seed, label, layout)
    strategy = spec.resolved_strategy(problem.free_dim)
    z, info, timing, score, samples = jnp.asarray(z0), SearchInfo(strategy=strategy), Timing(), None, None
    if spec.portfolio and any(m.runs_at(problem.free_dim) for m in spec.portfolio):
        found = _portfolio(spec, problem, z, seed, label, layout)
        z, info, timing, score, samples = jnp.asarray(found.z), found.info, found.time, found.fitness, found.samples
    on = resampled(problem, spec.grid_for(problem.family.bucket, problem.grid.size))
    if spec.evolutionary:
        result, t = run_search(spec, on, z, seed, label=label, layout=layout)
        z, info, timing = jnp.asarray(result.best), info.then(search_info(result)), timing + t
        score, samples = float(result.best_fitness), on.grid.size
    if spec.refine is not None:
        result, t = run_refine(spec.refine, on, z)
        z, info, timing = jnp.asarray(result.best), info.then(refine_info(result, on.constrained)), timing + t
        score, samples = _refined_fitness(result, on), on.grid.size
    return Searched(np.asarray(z), dataclasses.replace(info, strategy=strategy), timing, score, samples)


def prefetch_method(spec: SearchSpec, problem: Problem, layout: PopulationLayout = DEFAULT_LAYOUT) -> None:
    """Start compiling, in the background, the programs :func:`run_method` will run for
    ``spec`` on ``problem`` (their shapes are known before the start is): the refinement of
    every stage and member (one program for all their schedules), the evolutionary stages."""
    z = jnp.zeros(problem.dim)
    if spec.order is not None and spec.order < problem.order:
        prefetch_method(dataclasses.replace(spec, order=None), at_order(problem, spec.order), layout)
        return
    for member in spec.portfolio or ():
        if member.runs_at(problem.free_dim):
            prefetch_method(member, problem, layout)
    on = resampled(problem, spec.grid_for(problem.family.bucket, problem.grid.size))
    if spec.refine is not None:
        prefetch(refine_program, engine_settings(spec.refine), for_one(on), z, schedule(spec.refine))
    if spec.evolutionary and not spec.progress_every:
        prefetch(search_program, (spec, problem.dim, layout), for_population(on, layout), jax.random.key(0), z, rank_promotion=True)


def stack(trees: list) -> object:
    """Pytrees of equal structure and shapes stacked along a new leading axis."""
    return jax.tree_util.tree_map(lambda *leaves: jnp.stack(leaves), *trees)


def _unstack(tree: object, i: int) -> object:
    return jax.tree_util.tree_map(lambda leaf: leaf[i], tree)


def _over(fn: Callable, batch_size: int) -> Callable:
    """``fn`` over the leading axis of its arguments: ``batch_size`` side by side (vmap),
    the groups one after another (``lax.map``); 1: no vmap at all (a vmap of width 1 would
    still turn every ``cond`` of the loops into a ``select`` of both branches)."""
    return lambda *args: jax.lax.map(lambda a: fn(*a), args, batch_size=None if batch_size == 1 else batch_size)


def batched_search_program(spec: SearchSpec, dim: int, batch_size: int, layout: PopulationLayout = DEFAULT_LAYOUT) -> Callable:
    """The evolutionary stage of :func:`run_method_batched`."""
    return _over(search_program(spec, dim, layout), batch_size)


def batched_refine_program(optimizer: str, memory: int, batch_size: int) -> Callable:
    """The refinement of :func:`run_method_batched` (one schedule for the whole batch)."""
    refine = refine_program(optimizer, memory)
    return lambda problems, z, sched: _over(lambda p, x: refine(p, x, sched), batch_size)(problems, z)


def run_method_batched(
    spec: SearchSpec, problems: Problem, z0: jax.Array, seed: int, batch_size: int = 1, layout: PopulationLayout = DEFAULT_LAYOUT
) -> list[Searched]:
    """:func:`run_method` for B problems at once, in one compiled program per stage.

    Args:
      problems: B problems of the same shapes and static settings, stacked
        (:func:`stack`); z0: (B, dim) their starts; seed: the evolutionary stage's seed
        (every problem gets the same key, as if each ran alone).
      batch_size: how many problems run side by side under ``vmap``; the rest of the batch
        runs after them inside the same program (``lax.map``). 1: one after another,
        best on a CPU, where a batched loop runs every member's branches and as many
        steps as its slowest member; B: all side by side, best on an accelerator.

    Returns:
      per problem, what :func:`run_method` gives (times: an equal share of the batch's). A
      spec with a portfolio or a lower search order runs :func:`run_method` on each
      problem in turn (its members' programs are not batched), so the answers are the
      same as each problem's alone.
    """
    B, dim = int(z0.shape[0]), int(z0.shape[1])
    if spec.portfolio or spec.order is not None:  # a portfolio's members and a lower order's search are not batched: each problem alone
        return [run_method(spec, _unstack(problems, i), jnp.asarray(z0[i]), seed, layout=layout) for i in range(B)]
    z = jnp.asarray(z0)
    infos, timing = [SearchInfo(strategy=spec.resolved_strategy(dim))] * B, Timing()
    if spec.evolutionary:
        keys = jnp.stack([jax.random.key(seed)] * B)
        settings = (spec, dim, batch_size, layout)
        result, t = run_program(batched_search_program, settings, for_population(problems, layout), keys, z, rank_promotion=True)
        z, timing = jnp.asarray(result.best), timing + t
        infos = [info.then(search_info(_unstack(result, i))) for i, info in enumerate(infos)]
    if spec.refine is not None:
        result, t = run_program(batched_refine_program, (*engine_settings(spec.refine), batch_size), problems, z, schedule(spec.refine))
        result = trimmed(result, spec.refine)
        z, timing = jnp.asarray(result.best), timing + t
        infos = [info.then(refine_info(_unstack(result, i), problems.constrained)) for i, info in enumerate(infos)]
    share = timing.shared(B)
    return [Searched(np.asarray(z[i]), info, share) for i, info in enumerate(infos)]
