"""One checked answer: which of a run's candidate motions it reports, and why.

Every caller that turns search output into an answer comes here: a Fourier run
(:func:`jaxpallet.plan.execute.execute_fourier`, and through it ``optimize``, a batch, a
pallet's transfers), every order of the sweep over M and the online planner. The rule is
written once, in :func:`checked_answer`:

1. the candidates, best first by the caller's own score (a search's answer; a warm start;
   an online call's refined candidates, ordered by their energy on the search grid), are
   measured on the report grid and against every limit on a grid ``limits.dense_factor``
   times denser (:func:`checked`), in that order, until one is within the limits (or the
   caller's deadline has passed: one is always measured); the best measured, by
   :func:`feasibility_first`, is the answer (a run that enforces no limit measures every
   candidate and reports the lowest energy: the limits it does not enforce are checked and
   reported, never ranked, as ``optimize`` with limits off reports its search's answer);
2. where it breaks an enforced bound between the search's samples and the caller allows a
   refinement, that bound is tightened by its excess (:func:`tighten`) and the answer
   refined again on the search's own grid, up to :data:`TIGHTENINGS` times;
3. a run that enforced limits and whose answer is still outside them reports its first
   fallback that is within them (the start of the search; for the online planner, a
   polynomial path) and says so (:class:`~jaxpallet.records.Fallback`); with none, the
   answer flagged infeasible. A run that enforced no limit reports its answer, measured.

:func:`feasibility_first` is the one ordering: within the limits before outside them,
then the lower energy within them, the smaller worst excess outside (the refinement's
compiled loop keeps its best iterate by the same rule on its own grid).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from collections.abc import Sequence

import jax.numpy as jnp
import numpy as np

from jaxpallet.model.limits import Bounds, LimitsSpec, check_peaks
from jaxpallet.plan.assess import Measures, measure, record_of
from jaxpallet.plan.runs import RunPlan
from jaxpallet.records import LIMITS, Fallback, Feasibility, RunRecord, SearchInfo, Timing
from jaxpallet.search.method import refine_info
from jaxpallet.search.problem import Problem, resampled
from jaxpallet.search.programs import in_parallel
from jaxpallet.search.refine import run_refine

TIGHTENINGS = 2
"""Times at most that a run tightens the bounds its dense check found broken and refines again."""
OVERSHOOT = 0.25
"""A tightening cuts a broken bound by its excess and by this fraction of the limits'
tolerance more (so that the refined answer lands inside the tolerance, not on its edge)."""


def feasibility_first(feasible: bool, energy: float, excess: float) -> tuple[bool, float]:
    """The sort key of an answer: within the limits first (by ``energy``, J), then outside
    them by ``excess`` (the worst ratio of a peak to its bound, or a violation)."""
    return (not feasible, float(energy) if feasible else float(excess))


@dataclasses.dataclass(frozen=True)
class Candidate:
    """A decision vector a run may report and where it comes from (``search``,
    ``warm_start``, ``poly345``, an atlas node, ...)."""

    z: np.ndarray
    source: str


@dataclasses.dataclass(frozen=True)
class Checked:
    """A decision vector with its :class:`~jaxpallet.plan.assess.Measures` on the report
    grid (and the dense grid of ``grid`` samples) and its feasibility from them."""

    z: np.ndarray
    measures: Measures
    grid: int
    feasibility: Feasibility

    @property
    def total(self) -> float:
        """The total energy W_S on the report grid, J."""
        return float(np.sum(np.asarray(self.measures.energy.total)))

    @property
    def key(self) -> tuple[bool, float]:
        """Its :func:`feasibility_first` sort key."""
        return feasibility_first(self.feasibility.feasible, self.total, self.feasibility.worst.ratio)


def checked(plan: RunPlan, problem: Problem, z: np.ndarray) -> Checked:
    """Measure a decision vector once (:func:`~jaxpallet.plan.assess.measure`): what its
    record reports and its feasibility on the dense grid."""
    measures, grid = measure(plan, z=z, problem=problem)
    T = float(problem.family.duration)
    peaks = check_peaks(problem.robot, plan.limits, problem.q0, problem.qf, T, measures.peaks, grid, plan.cell)
    return Checked(np.asarray(z), measures, grid, peaks)


def tighten(problem: Problem, checked: Feasibility, spec: LimitsSpec) -> Problem | None:
    """The problem with each enforced bound that the dense check found broken (beyond the
    tolerance) cut by its excess, and the cell's margin raised by the clearance it lacked;
    None when nothing enforced is broken."""
    changed, new = False, {}
    for k in LIMITS:
        ratio = np.asarray(checked.limits[k].ratio)
        bound = np.asarray(getattr(problem.bounds, k))
        broken = (ratio > 1.0 + spec.tolerance) & np.isfinite(bound)  # finite: enforced
        changed |= bool(np.any(broken))
        new[k] = jnp.asarray(np.where(broken, bound * (1.0 + OVERSHOOT * spec.tolerance) / np.maximum(ratio, 1.0), bound))
    problem = problem.replace(bounds=Bounds(**new))
    clear = checked.limits.get("clearance")
    if clear is not None and problem.clearance and clear.ratio[0] > 1.0 + spec.tolerance:
        lacking = float(clear.bound[0]) - float(clear.peak[0])
        margin = np.asarray(problem.cell.margin) + lacking * (1.0 + OVERSHOOT * spec.tolerance)
        problem, changed = problem.replace(cell=problem.cell.replace(margin=margin)), True
    return problem if changed else None


@dataclasses.dataclass(frozen=True)
class Answer:
    """What :func:`checked_answer` decided: the candidate reported (a fallback's, or a
    tightened refinement's, whose source is the candidate it refined), its measures, the
    fallback taken, the tightenings run (their evaluations and time), and how many
    candidates were measured."""

    source: str
    checked: Checked
    fallback: Fallback = Fallback.NONE
    tightenings: int = 0
    evaluations: int = 0
    time: Timing = dataclasses.field(default_factory=Timing)
    measured: int = 1

    @property
    def z(self) -> np.ndarray:
        return self.checked.z

    @property
    def feasible(self) -> bool:
        return self.checked.feasibility.feasible

    def told(self, info: SearchInfo) -> SearchInfo:
        """A search's info with what deciding its answer added: the tightenings, their
        evaluations, the fallback taken."""
        return dataclasses.replace(
            info, tightenings=info.tightenings + self.tightenings, evaluations=info.evaluations + self.evaluations, fallback=self.fallback
        )

    def record(self, plan: RunPlan, robot, task, problem: Problem, info: SearchInfo, time: Timing) -> RunRecord:
        """The run's :class:`~jaxpallet.records.RunRecord` of this answer, from the measures
        and feasibility it was decided by (``problem``: the report grid's, whose boundary
        angles are the task's)."""
        c = self.checked
        boundary = (problem.q0, problem.qf)
        return record_of(
            plan, robot, task, c.measures, c.grid, problem=problem, info=info, time=time, boundary=boundary, feasibility=c.feasibility
        )


def answer_key(constrained: bool, feasible: bool, energy: float, excess: float) -> tuple[bool, float]:
    """The sort key of an answer of a problem: :func:`feasibility_first` where the problem
    enforces a limit (``constrained``), else the energy alone (the ratings it does not
    enforce are reported, never ranked)."""
    return feasibility_first(feasible, energy, excess) if constrained else (False, float(energy))


def _ranking(problem: Problem):
    """How a problem's measured candidates rank (:func:`answer_key`)."""
    return lambda c: answer_key(problem.constrained, c.feasibility.feasible, c.total, c.feasibility.worst.ratio)


def _first_within(plan: RunPlan, problem: Problem, candidates: Sequence[Candidate], deadline: float) -> tuple[str, Checked, int]:
    """Step 1: measure the candidates best first until one is within the limits (or the
    deadline, a ``perf_counter`` time, has passed): the best measured (its source, its
    measures) and how many were. A problem that enforces no limit measures every candidate
    and its answer is the lowest energy (the ratings it breaks are reported, not ranked)."""
    best: tuple[Candidate, Checked] | None = None
    measured = 0
    key = _ranking(problem)
    for candidate in candidates:
        if measured and time.perf_counter() > deadline:
            break
        seen = checked(plan, problem, candidate.z)
        measured += 1
        if best is None or key(seen) < key(best[1]):
            best = (candidate, seen)
        if seen.feasibility.feasible and problem.constrained:
            break
    if best is None:
        raise ValueError("checked_answer needs at least one candidate")
    return best[0].source, best[1], measured


def _tightened(
    plan: RunPlan, problem: Problem, target: Problem, best: Checked, most: int = TIGHTENINGS
) -> tuple[Checked, int, int, Timing]:
    """Step 2: tighten what the dense check found broken and refine again on the search's
    grid (``target``), up to ``most`` times; a result replaces the answer when it is within
    the limits or breaks them by less."""
    search, spec = plan.search, plan.limits
    rounds = evaluations = 0
    timing = Timing()
    while not best.feasibility.feasible and rounds < most:
        tightened = tighten(target, best.feasibility, spec)
        if tightened is None:
            break
        target = tightened
        result, t = run_refine(search.refine, target, jnp.asarray(best.z))
        rounds, evaluations, timing = rounds + 1, evaluations + refine_info(result, True).evaluations, timing + t
        candidate = checked(plan, problem, np.asarray(result.best))
        if candidate.feasibility.worst.ratio < best.feasibility.worst.ratio or candidate.feasibility.feasible:
            best = candidate
    return best, rounds, evaluations, timing


def checked_answer(
    plan: RunPlan,
    problem: Problem,
    candidates: Sequence[Candidate],
    *,
    fallbacks: Sequence[Candidate] = (),
    fallback: Fallback = Fallback.START,
    refine: bool = True,
    target: Problem | None = None,
    deadline: float = math.inf,
) -> Answer:
    """The answer a run reports among ``candidates`` (best first by the caller's score),
    by the rule of the module docstring.

    Args:
      plan: the run's plan (its limits and cell are what the answer is checked against;
        its search's refinement, and grid, what a tightening runs).
      problem: the run's problem on its report grid.
      fallbacks: what the run reports, in this order, when its answer is outside the
        limits it enforced (the first within them); ``fallback``: what the record calls that
        (:attr:`Fallback.START`, :attr:`Fallback.POLYNOMIAL`).
      refine: tighten and refine an answer outside the limits (needs ``plan.search.refine``).
      target: the problem the search ran on, which a tightening refines (None: ``problem``
        on the plan's search grid, ``plan.search.grid_for``).
      deadline: a ``time.perf_counter`` time after which no further candidate is measured.
    """
    source, best, measured = _first_within(plan, problem, list(candidates), deadline)
    rounds, evaluations, timing = 0, 0, Timing()
    can_refine = refine and plan.search is not None and plan.search.refine is not None
    if not best.feasibility.feasible and problem.constrained and can_refine:
        if target is None:
            target = resampled(problem, plan.search.grid_for(problem.family.bucket, problem.grid.size))
        best, rounds, evaluations, timing = _tightened(plan, problem, target, best)
    answer = Answer(source, best, Fallback.NONE, rounds, evaluations, timing, measured)
    if best.feasibility.feasible or not problem.constrained:  # (a search that enforced nothing reports its answer)
        return answer
    for candidate in fallbacks:
        seen = checked(plan, problem, candidate.z)
        if seen.feasibility.feasible:
            return dataclasses.replace(answer, source=candidate.source, checked=seen, fallback=fallback)
    return dataclasses.replace(answer, fallback=Fallback.INFEASIBLE)


def tightened(plan: RunPlan, problem: Problem, target: Problem, answer: Answer, rounds: int = 1) -> Answer:
    """An answer outside the limits tightened (step 2 of :func:`checked_answer`, up to
    ``rounds`` times) without measuring its candidates again: for a caller that decided
    step 1 without the time to tighten, and has it after all."""
    if answer.feasible or not problem.constrained:
        return answer
    best, n, evaluations, timing = _tightened(plan, problem, target, answer.checked, rounds)
    return dataclasses.replace(
        answer, checked=best, tightenings=answer.tightenings + n, evaluations=answer.evaluations + evaluations, time=answer.time + timing
    )


def checked_each(plan: RunPlan, problem: Problem, candidates: Sequence[Candidate], *, target: Problem | None = None) -> Answer:
    """Every candidate decided as a run of its own decides its answer (:func:`checked_answer`
    of that candidate alone: its dense check and, outside the limits, its tightenings), and
    the best of them (:func:`feasibility_first`; the energy alone where the problem enforces
    nothing; the first listed among equals). For a caller whose candidates are several
    searches' answers and a start (an order of the sweep over M): a search's answer just
    outside a bound between its samples is tightened, as ``optimize`` would tighten it,
    even where a higher candidate is within the limits. The answer counts every candidate's
    measures, tightenings and their evaluations and time. The candidates are decided on
    the machine's cores at once (:func:`~jaxpallet.search.programs.in_parallel`: each
    alone, so the same answers)."""
    if not candidates:
        raise ValueError("checked_each needs at least one candidate")
    answers = in_parallel([functools.partial(checked_answer, plan, problem, [c], target=target) for c in candidates])
    key = _ranking(problem)
    best = answers[min(range(len(answers)), key=lambda i: (key(answers[i].checked), i))]
    timing = functools.reduce(lambda a, b: a + b, (a.time for a in answers))
    return dataclasses.replace(
        best,
        tightenings=sum(a.tightenings for a in answers),
        evaluations=sum(a.evaluations for a in answers),
        time=timing,
        measured=sum(a.measured for a in answers),
    )


__all__ = [
    "TIGHTENINGS",
    "Answer",
    "Candidate",
    "Checked",
    "answer_key",
    "checked",
    "checked_answer",
    "checked_each",
    "feasibility_first",
    "tighten",
    "tightened",
]
