"""Executing one run: a polynomial law, or a search over the Fourier family, its
checked answer, and its record.

A Fourier run starts from the better of the polynomial paths (3-4-5, 4-5-6-7; within the
limits first, :func:`~jaxpallet.plan.answer.feasibility_first`), searches, and reports the
answer :func:`~jaxpallet.plan.answer.checked_answer` decides: the search's, measured on
its report grid and against every limit on the dense grid, tightened and refined again
where a peak between the search's samples breaks an enforced bound, and the start instead
where the answer is still outside the limits the run enforced and the start is within
them (its search info's ``fallback`` says so). The record is built from the reported
answer's measures (:func:`jaxpallet.plan.assess.record_of`); its timing counts what the
run compiled (:mod:`jaxpallet._compiles`).
"""

from __future__ import annotations

import dataclasses
import time

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet._compiles import compile_log
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Boundary, Task
from jaxpallet.plan.answer import Answer, Candidate, checked, checked_answer
from jaxpallet.plan.assess import assess
from jaxpallet.plan.runs import RunPlan
from jaxpallet.records import RunRecord, Timing
from jaxpallet.search.evolution import SearchSpec
from jaxpallet.search.layout import DEFAULT_LAYOUT, PopulationLayout
from jaxpallet.search.method import Searched, prefetch_method, run_method
from jaxpallet.search.objective import fitness, total_energy
from jaxpallet.search.problem import Problem, make_problem
from jaxpallet.search.starts import fit_problem, polynomial_starts


def problem_of(plan: RunPlan, robot: Robot, task: Task, boundary: Boundary | None = None) -> Problem:
    """The search problem of a Fourier plan: its order, grid, limits and objective;
    ``boundary``: the task's joint angles at S0 and Sf (None: by inverse kinematics)."""
    settings = {"samples": plan.samples, "synthesis": plan.synthesis, "scale_power": plan.scale_power, "cell": plan.cell}
    return make_problem(robot, task, plan.M, limits=plan.limits, energy=plan.energy, boundary=boundary, **settings)


@dataclasses.dataclass(frozen=True)
class Start:
    """Where a search starts: its decision vector, its name (``poly345``, ``poly4567``,
    ``particular``, or what a warm start came from) and its total energy on the report
    grid, J (None: not measured)."""

    z: np.ndarray
    name: str
    energy: float | None = None


def start_point(robot: Robot, task: Task, problem: Problem, spec: SearchSpec, plan: RunPlan | None = None) -> Start:
    """Where a search starts: z = 0 (``init: particular``), or the better polynomial path
    (3-4-5, 4-5-6-7; 4-5-6-7 only with zero boundary jerk; fitted by one compiled program,
    :func:`~jaxpallet.search.starts.polynomial_starts`): under limits the one within them
    on the dense grid, else the lower energy. With ``plan`` (the run's), the paths are
    measured as its answer will be (:func:`checked`) and the start's energy is known."""
    if spec.init == "particular":
        return Start(np.zeros(problem.dim), "particular")
    laws = ("poly4567",) if problem.family.zero_jerk else ("poly345", "poly4567")
    if not problem.constrained:
        laws = laws[:1]
    z = np.asarray(polynomial_starts(problem, fit_problem(robot, task, problem), laws))
    if plan is None:
        if len(laws) == 1:
            return Start(z[0], laws[0])
        best = int(np.argmin([float(fitness(problem, jnp.asarray(x))) for x in z]))
        return Start(z[best], laws[best])
    seen = [checked(plan, problem, x) for x in z]
    best = min(range(len(laws)), key=lambda k: seen[k].key)
    return Start(z[best], laws[best], seen[best].total)


def execute_fourier(
    plan: RunPlan,
    robot: Robot,
    task: Task,
    *,
    boundary: Boundary | None = None,
    label: str = "",
    layout: PopulationLayout = DEFAULT_LAYOUT,
    start: np.ndarray | None = None,
    started_from: str = "warm start",
    searched: Searched | None = None,
    progress: bool = False,
) -> tuple[RunRecord, np.ndarray]:
    """Search a Fourier run and record it; ``boundary``: the task's joint angles at S0 and
    Sf (None: by inverse kinematics); ``start`` (a decision vector of the same family,
    named ``started_from``) replaces the polynomial start (a warm start); ``progress``:
    print the evolutionary stage's progress every ``search.progress_every`` generations.

    ``searched``: the answer of a search from ``start`` that ran elsewhere (batched with
    other tasks, :mod:`jaxpallet.plan.batch`): it is checked, tightened if need be and
    recorded as if this run had searched it."""
    t_start = time.perf_counter()
    with compile_log() as log:
        problem = problem_of(plan, robot, task, boundary)
        spec = plan.search if progress else plan.search.quiet()
        if searched is None:
            prefetch_method(spec, problem, layout)  # the search's programs compile while the start is found
        begin = start_point(robot, task, problem, plan.search, plan) if start is None else Start(np.asarray(start), started_from)
        z0 = jnp.asarray(begin.z)
        if searched is None:
            searched = run_method(spec, problem, z0, plan.seed, label=label or plan.name, layout=layout)
        searched, answer = within_limits(problem, z0, searched, plan)
        energy = begin.energy if begin.energy is not None else float(total_energy(problem, z0))
        info = dataclasses.replace(searched.info, started_from=begin.name, start_energy=energy)
        record = answer.record(plan, robot, task, problem, info, searched.time)
    timing = record.time.compiled(log)
    return dataclasses.replace(record, time=dataclasses.replace(timing, wall_s=time.perf_counter() - t_start)), answer.z


def within_limits(problem: Problem, z0: jax.Array, searched: Searched, plan: RunPlan) -> tuple[Searched, Answer]:
    """A search's answer, started from ``z0``, as the run reports it
    (:func:`~jaxpallet.plan.answer.checked_answer`: the dense check, its tightenings, the
    start as the fallback), and the search with its info saying how many tightenings ran
    and what was reported."""
    answer = checked_answer(plan, problem, [Candidate(np.asarray(searched.z), "search")], fallbacks=[Candidate(np.asarray(z0), "start")])
    return Searched(answer.z, answer.told(searched.info), searched.time + answer.time), answer


def execute_polynomial(plan: RunPlan, robot: Robot, task: Task, boundary: Boundary | None = None) -> RunRecord:
    """A polynomial law of the task (3-4-5 or 4-5-6-7: nothing to search)."""
    t_start = time.perf_counter()
    with compile_log() as log:
        record = assess(plan, robot, task, boundary=boundary)
    return dataclasses.replace(record, time=Timing(wall_s=time.perf_counter() - t_start).compiled(log))


def execute(
    plan: RunPlan,
    robot: Robot,
    task: Task,
    *,
    boundary: Boundary | None = None,
    label: str = "",
    layout: PopulationLayout = DEFAULT_LAYOUT,
    start: np.ndarray | None = None,
    progress: bool = False,
) -> tuple[RunRecord, np.ndarray | None]:
    """Run a plan: its record and decision vector (None for a polynomial); ``boundary``:
    the task's joint angles at S0 and Sf (None: by inverse kinematics); ``start``: a warm
    start for a Fourier search; ``progress``: print the search's progress."""
    if plan.polynomial:
        return execute_polynomial(plan, robot, task, boundary), None
    return execute_fourier(plan, robot, task, boundary=boundary, label=label, layout=layout, start=start, progress=progress)


def evaluate(plan: RunPlan, robot: Robot, task: Task, z: np.ndarray | None, boundary: Boundary | None = None) -> RunRecord:
    """The record of a plan's motion without searching (a Fourier run's decision vector
    ``z`` given): for records written before a field existed."""
    if plan.polynomial:
        return execute_polynomial(plan, robot, task, boundary)
    return assess(plan, robot, task, jnp.asarray(z), problem=problem_of(plan, robot, task, boundary=boundary))
