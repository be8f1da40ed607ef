"""Serving a move from warm starts: the one way the online planner
(:class:`~jaxpallet.cell.online.Planner`) and a pallet's transfers
(:mod:`jaxpallet.cell.transfers`) answer a move.

A :class:`Call` is one move to serve: its task, the plan its answer is checked and recorded
under (order, report grid, limits, cell), its problems on the refinement's grid and on the
report grid, its candidates (decision vectors, where each comes from) and the atlas's
prediction of its minimum. Serving it is

1. every candidate scored and the ``refined`` best (by energy times one plus the worst
   violation: a start that grazes a limit still ranks by its energy) refined one after another (a
   continuation at small smoothing widths, a :class:`~jaxpallet.search.refine.RefineSpec`),
   in one compiled program (:func:`serve_program`); many calls are served by the machine's
   cores in threads, each thread taking the next call (:func:`serve_calls`): every call of
   one shape runs the same program, whichever round or pass it comes from (on a CPU a
   ``vmap`` of these loops costs more than running them in turn). A single call (the
   online planner's) gives the cores to its candidates instead: scored by one program,
   each refined by its own run on a thread (:func:`serve_side_by_side`; the same
   refinements, 1.6-1.9 times faster on two cores than in turn);
2. the answer :func:`~jaxpallet.plan.answer.checked_answer` decides (:func:`answer_of`):
   the refined candidates in feasibility-first order on the refinement's grid, each
   measured on the report grid and against every limit on the dense grid until one is
   within them, a broken bound tightened and refined again where the caller has the time,
   the lower polynomial path within the limits as the fallback;
3. the warm-start rule's verdict (:func:`~jaxpallet.cell.warm.judge`): within the limits and
   at most ``accept`` above the prediction.

The online planner serves one call within its deadline (its evaluation budget in the
schedule, no tightening); a pallet serves all its transfers at once, then serves the
moves the rule rejected again from their neighbours' answers.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet.cell.warm import Decision, judge
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task
from jaxpallet.plan.answer import Answer, Candidate, checked_answer, feasibility_first
from jaxpallet.plan.runs import RunPlan
from jaxpallet.records import Fallback, RunRecord, SearchInfo, StopReason, Timing
from jaxpallet.search.objective import fitness, start_score
from jaxpallet.search.problem import Problem
from jaxpallet.search.programs import compiled
from jaxpallet.search.refine import RefineResult, RefineSpec, Schedule, engine_settings, refine_program, schedule
from jaxpallet.search.starts import polynomial_starts

T = TypeVar("T")

LAWS = ("poly345", "poly4567")
"""The polynomial paths every call also scores (and falls back on)."""


def with_laws(problem: Problem, starts: Sequence[np.ndarray], sources: Sequence[str], count: int) -> tuple[np.ndarray, list[str]]:
    """A call's candidates, (count, dim), and where each comes from: ``starts`` (from
    ``sources``), then the polynomial paths (:data:`LAWS`) as decision vectors of
    ``problem``, the list padded with its first entry and cut to ``count``."""
    starts = [*starts, *np.asarray(polynomial_starts(problem, None, LAWS))]
    sources = [*sources, *LAWS]
    starts += [starts[0]] * (count - len(starts))
    sources += [sources[0]] * (count - len(sources))
    return np.stack(starts[:count]), sources[:count]


@dataclasses.dataclass(frozen=True)
class Call:
    """One move to serve.

    Attributes:
      task: the move.
      plan: what its answer is checked and recorded under (order, report grid, limits,
        cell; its search: the serving refinement, which a tightening runs).
      coarse: the move's problem on the refinement's grid; report: on the report grid.
      starts: (k, dim) its candidates; sources: where each comes from (the polynomial
        paths named as in :data:`LAWS`).
      predicted: the atlas's prediction of its minimum, J (None: none).
      inside: whether the move lies in the atlas's region.
    """

    task: Task
    plan: RunPlan
    coarse: Problem
    report: Problem
    starts: np.ndarray
    sources: tuple[str, ...]
    predicted: float | None = None
    inside: bool = True

    @property
    def laws(self) -> list[Candidate]:
        """The polynomial paths among the candidates (the fallbacks)."""
        return [Candidate(np.asarray(self.starts[k]), s) for k, s in enumerate(self.sources) if s in LAWS]


@dataclasses.dataclass(frozen=True)
class Refined:
    """What the serving program gave for one call: every candidate's fitness, the refined
    candidates (lowest first by :func:`~jaxpallet.plan.answer.feasibility_first` on the
    refinement's grid) and the evaluations spent."""

    fitness: np.ndarray
    tried: list[Candidate]
    evaluations: int


@dataclasses.dataclass(frozen=True)
class Served:
    """A served call: the answer, its record (its search info saying where it started, the
    verdict and the expected gap) and the warm-start rule's decision."""

    answer: Answer
    record: RunRecord
    decision: Decision


def score_program(refined: int):
    """``(problem, candidates (k, dim)) -> (fitness (k,), the indices of the ``refined``
    best)``: every candidate scored, ranked by :func:`~jaxpallet.search.objective.start_score`."""

    def run(problem: Problem, candidates: jax.Array) -> tuple[jax.Array, jax.Array]:
        f = jax.vmap(lambda z: fitness(problem, z))(candidates)
        return f, jnp.argsort(jax.vmap(lambda z: start_score(problem, z))(candidates))[:refined]

    return run


def serve_program(optimizer: str, memory: int, refined: int):
    """``(problem, candidates (k, dim), schedule) -> (fitness (k,), refinements of the
    ``refined`` best, their indices)``: :func:`score_program`, then the ``refined`` best
    refined one after another in the same program."""
    refine, score = refine_program(optimizer, memory), score_program(refined)

    def run(problem: Problem, candidates: jax.Array, sched: Schedule) -> tuple[jax.Array, RefineResult, jax.Array]:
        f, best = score(problem, candidates)
        return f, jax.lax.map(lambda z: refine(problem, z, sched), candidates[best]), best

    return run


def serve_side_by_side(
    problem: Problem, starts: np.ndarray, sched: Schedule, spec: RefineSpec, refined: int, pool: ThreadPoolExecutor
) -> tuple[np.ndarray, RefineResult, np.ndarray]:
    """One call's :func:`serve_program` output (host arrays) with its refinements run side
    by side on ``pool``'s threads, one candidate each (:func:`score_program`, then
    :func:`~jaxpallet.search.refine.refine_program` per candidate): what one call does
    with the cores that :func:`refine_calls` gives to many calls."""
    candidates = jnp.asarray(starts)
    score = compiled(score_program, (int(refined),), problem, candidates)
    f, best = jax.device_get(score(problem, candidates))
    refine = compiled(refine_program, engine_settings(spec), problem, candidates[0], sched)
    runs = list(pool.map(lambda b: jax.device_get(refine(problem, candidates[b], sched)), best.tolist()))
    return f, jax.tree_util.tree_map(lambda *x: np.stack(x), *runs), best


def refined_of(call: Call, f, result: RefineResult, best) -> Refined:
    """One call's :class:`Refined` from the serving program's output."""
    energy, violation = np.asarray(result.best_energy), np.asarray(result.best_violation)
    slack = float(call.coarse.slack)
    order = sorted(range(len(energy)), key=lambda i: feasibility_first(violation[i] <= slack, energy[i], violation[i]))
    tried = [Candidate(np.asarray(result.best[i]), call.sources[int(best[i])]) for i in order]
    return Refined(np.asarray(f), tried, int(np.sum(np.asarray(result.evaluations))))


def answer_of(call: Call, tried: Sequence[Candidate], *, tighten: bool, deadline: float = math.inf) -> Answer:
    """The call's answer (:func:`~jaxpallet.plan.answer.checked_answer`): the refined
    candidates, best first, checked on the dense grid until one is within the limits (or
    ``deadline``, a ``perf_counter`` time, has passed); ``tighten``: a broken bound tightened
    and refined again on the refinement's grid; where none is within the limits, the lower
    polynomial path within them."""
    laws = call.laws
    return checked_answer(
        call.plan, call.report, tried, fallbacks=laws, fallback=Fallback.POLYNOMIAL, refine=tighten, target=call.coarse, deadline=deadline
    )


def verdict(call: Call, record: RunRecord, accept: float) -> tuple[RunRecord, Decision]:
    """The record with the warm-start rule's verdict (:func:`~jaxpallet.cell.warm.judge`)
    and expected gap in its search info, and the decision."""
    decision = judge(record, call.predicted, accept)
    gap = None if decision.excess is None else 100.0 * decision.excess
    info = dataclasses.replace(record.search_info, served=decision.verdict, expected_gap_pct=gap)
    return dataclasses.replace(record, search_info=info), decision


def record_of(robot: Robot, call: Call, refined: Refined, answer: Answer, strategy: str, seconds: Timing) -> RunRecord:
    """The call's run record of ``answer``."""
    info = SearchInfo(
        strategy=strategy,
        evaluations=refined.evaluations + len(refined.fitness) + answer.evaluations,
        stop=StopReason.REFINED,
        start_energy=float(np.min(refined.fitness)),
        started_from=answer.source,
        fallback=answer.fallback,
        tightenings=answer.tightenings,
    )
    return answer.record(call.plan, robot, call.task, call.report, info, seconds)


def cores() -> int:
    """The threads :func:`serve_calls` splits its calls over: the machine's cores (at most 4)."""
    return max(1, min(4, os.cpu_count() or 1))


def refine_calls(
    calls: Sequence[Call], spec: RefineSpec, refined: int, then: Callable[[Call, Refined, float], T], threads: int | None = None
) -> list[T]:
    """Refine calls (:func:`serve_program`, one compiled program for every call of one shape,
    each call its own run of it), ``threads`` (None: :func:`cores`) of them at a time, each
    thread taking the next call as it finishes one; ``then(call, refined, seconds)`` runs on
    each call's :class:`Refined` in the thread that refined it (``seconds``: its run);
    returns what it gave, in the calls' order."""
    if not calls:
        return []
    sched = schedule(spec)
    settings = (*engine_settings(spec), int(refined))

    def run(call: Call) -> T:
        starts = jnp.asarray(call.starts)
        program = compiled(serve_program, settings, call.coarse, starts, sched)
        t0 = time.perf_counter()
        f, result, best = jax.device_get(program(call.coarse, starts, sched))
        return then(call, refined_of(call, f, result, best), time.perf_counter() - t0)

    with ThreadPoolExecutor(max(1, min(threads or cores(), len(calls)))) as pool:
        return list(pool.map(run, calls))


def serve_calls(
    robot: Robot, calls: Sequence[Call], spec: RefineSpec, refined: int, accept: float, strategy: str, threads: int | None = None
) -> list[Served]:
    """Serve calls side by side (:func:`refine_calls`), each answer checked, tightened where
    need be and judged (``accept``) in the thread that refined it. A served record's time
    is its refinement's and its own check's."""

    def served(call: Call, mine: Refined, run_s: float) -> Served:
        t1 = time.perf_counter()
        answer = answer_of(call, mine.tried, tighten=True)
        seconds = run_s + time.perf_counter() - t1
        record = record_of(robot, call, mine, answer, strategy, Timing(run_s=seconds, wall_s=seconds))
        record, decision = verdict(call, record, accept)
        return Served(answer, record, decision)

    return refine_calls(calls, spec, refined, served, threads)


__all__ = [
    "LAWS",
    "Call",
    "Refined",
    "Served",
    "answer_of",
    "record_of",
    "refine_calls",
    "refined_of",
    "score_program",
    "serve_calls",
    "serve_program",
    "serve_side_by_side",
    "verdict",
    "with_laws",
]
