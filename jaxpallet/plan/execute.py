"""Executing one run: a polynomial law, or a search over the Fourier family, its
feasibility on a dense grid, and its record.

A Fourier run starts from the better of the polynomial paths (3-4-5, 4-5-6-7; within the
limits first), searches, then checks its answer on a grid ``limits.dense_factor`` times
denser than its own. Where a peak between the search's samples breaks an enforced bound,
that bound is tightened by the excess and the answer refined again (twice at most). A run
whose answer is still outside the limits says so (its search info's ``fallback``), and
reports the start instead when the start is within them. The record is
:func:`jaxpallet.plan.assess.assess`'s.
"""

from __future__ import annotations

import dataclasses
import time

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet.model.limits import Bounds, LimitsSpec
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task
from jaxpallet.plan.assess import assess, feasibility
from jaxpallet.plan.runs import RunPlan
from jaxpallet.records import Fallback, Feasibility, RunRecord
from jaxpallet.search.evolution import SearchSpec
from jaxpallet.search.layout import DEFAULT_LAYOUT, PopulationLayout
from jaxpallet.search.method import Searched, refine_info, run_method
from jaxpallet.search.problem import Problem, fitness, make_problem, polynomial_start, total_energy
from jaxpallet.search.refine import run_refine

TIGHTENINGS = 2
"""Times at most that a run tightens the bounds its dense check found broken and refines again."""


def problem_of(plan: RunPlan, robot: Robot, task: Task, layout: PopulationLayout = DEFAULT_LAYOUT) -> Problem:
    """The search problem of a Fourier plan: its order, grid, limits and objective."""
    settings = {"samples": plan.samples, "synthesis": plan.synthesis, "scale_power": plan.scale_power}
    return make_problem(robot, task, plan.M, layout=layout, limits=plan.limits, energy=plan.energy, **settings)


def start_point(robot: Robot, task: Task, problem: Problem, spec: SearchSpec) -> tuple[jax.Array, str]:
    """Where a search starts, and its name: z = 0 (``init: particular``), or the better
    polynomial path (3-4-5, 4-5-6-7; 4-5-6-7 only with zero boundary jerk) by the
    problem's fitness, so a path within the limits is preferred."""
    if spec.init == "particular":
        return jnp.zeros(problem.dim), "particular"
    laws = ("poly4567",) if problem.family.zero_jerk else ("poly345", "poly4567")
    starts = [polynomial_start(robot, task, problem, law) for law in laws]
    if not problem.constrained:
        return starts[0], laws[0]
    best = int(np.argmin([float(fitness(problem, z)) for z in starts]))
    return starts[best], laws[best]


def tighten(problem: Problem, checked: Feasibility, spec: LimitsSpec) -> Problem | None:
    """The problem with each enforced bound that the dense check found broken (beyond the
    tolerance) cut by its excess; None when nothing enforced is broken."""
    changed, new = False, {}
    for k in checked.limits:
        ratio = np.asarray(checked.limits[k].ratio)
        bound = np.asarray(getattr(problem.bounds, k))
        broken = (ratio > 1.0 + spec.tolerance) & np.isfinite(bound)  # finite: enforced
        changed |= bool(np.any(broken))
        new[k] = jnp.asarray(np.where(broken, bound * (1.0 + 0.25 * spec.tolerance) / np.maximum(ratio, 1.0), bound))
    return problem.replace(bounds=Bounds(**new)) if changed else None


def within_limits(problem: Problem, z0: jax.Array, searched: Searched, plan: RunPlan) -> Searched:
    """A search's answer checked on the dense grid: where an enforced bound breaks between
    the search's samples, tightened and refined again (up to :data:`TIGHTENINGS` times);
    an answer still outside the limits is replaced by the start when the start is within
    them. The returned search info says how many tightenings ran and what was reported."""
    spec, refine = plan.limits, plan.search.refine
    z, info, timing = searched.z, searched.info, searched.time
    checked = feasibility(problem, z, spec)
    while not checked.feasible and refine is not None and problem.constrained and info.tightenings < TIGHTENINGS:
        tightened = tighten(problem, checked, spec)
        if tightened is None:
            break
        problem = tightened
        result, t = run_refine(refine, problem, jnp.asarray(z))
        timing = timing + t
        info = dataclasses.replace(
            info, tightenings=info.tightenings + 1, evaluations=info.evaluations + refine_info(result, True).evaluations
        )
        candidate = np.asarray(result.best)
        candidate_check = feasibility(problem, candidate, spec)
        if candidate_check.worst.ratio < checked.worst.ratio or candidate_check.feasible:
            z, checked = candidate, candidate_check
    if not checked.feasible:
        if feasibility(problem, z0, spec).feasible:
            return Searched(np.asarray(z0), dataclasses.replace(info, fallback=Fallback.START), timing)
        info = dataclasses.replace(info, fallback=Fallback.INFEASIBLE)
    return Searched(np.asarray(z), info, timing)


def execute_fourier(
    plan: RunPlan,
    robot: Robot,
    task: Task,
    *,
    label: str = "",
    layout: PopulationLayout = DEFAULT_LAYOUT,
    start: np.ndarray | None = None,
    started_from: str = "warm start",
    searched: Searched | None = None,
    progress: bool = False,
) -> tuple[RunRecord, np.ndarray]:
    """Search a Fourier run and record it; ``start`` (a decision vector of the same family,
    named ``started_from``) replaces the polynomial start (a warm start); ``progress``:
    print the evolutionary stage's progress every ``search.progress_every`` generations.

    ``searched``: the answer of a search from ``start`` that ran elsewhere (batched with
    other tasks, :mod:`jaxpallet.plan.batch`): it is checked, tightened if need be and
    recorded as if this run had searched it."""
    t_start = time.perf_counter()
    problem = problem_of(plan, robot, task, layout)
    z0, started_from = start_point(robot, task, problem, plan.search) if start is None else (jnp.asarray(start), started_from)
    if searched is None:
        spec = plan.search if progress else plan.search.quiet()
        searched = run_method(spec, problem, z0, plan.seed, label=label or plan.name)
    searched = within_limits(problem, z0, searched, plan)
    start_energy = float(total_energy(problem, jnp.asarray(z0)))
    info = dataclasses.replace(searched.info, start_energy=start_energy, started_from=started_from)
    record = assess(plan, robot, task, searched.z, problem=problem, info=info, time=searched.time, started=t_start)
    return record, searched.z


def execute_polynomial(plan: RunPlan, robot: Robot, task: Task) -> RunRecord:
    """A polynomial law of the task (3-4-5 or 4-5-6-7: nothing to search)."""
    t_start = time.perf_counter()
    return assess(plan, robot, task, started=t_start)


def execute(
    plan: RunPlan,
    robot: Robot,
    task: Task,
    *,
    label: str = "",
    layout: PopulationLayout = DEFAULT_LAYOUT,
    start: np.ndarray | None = None,
    progress: bool = False,
) -> tuple[RunRecord, np.ndarray | None]:
    """Run a plan: its record and decision vector (None for a polynomial); ``start``: a
    warm start for a Fourier search; ``progress``: print the search's progress."""
    if plan.polynomial:
        return execute_polynomial(plan, robot, task), None
    return execute_fourier(plan, robot, task, label=label, layout=layout, start=start, progress=progress)


def evaluate(plan: RunPlan, robot: Robot, task: Task, z: np.ndarray | None) -> RunRecord:
    """The record of a plan's motion without searching (a Fourier run's decision vector
    ``z`` given): for records written before a field existed."""
    if plan.polynomial:
        return execute_polynomial(plan, robot, task)
    return assess(plan, robot, task, jnp.asarray(z), problem=problem_of(plan, robot, task))
