"""Executing one run: a polynomial law, or a search over the Fourier family, its
feasibility on a dense grid, and its record.

A Fourier run starts from the better of the polynomial paths (3-4-5, 4-5-6-7; within the
limits first), searches, then measures its answer once (:func:`checked`): on its report
grid and against every limit on a grid ``limits.dense_factor`` times denser. Where a peak
between the search's samples breaks an enforced bound, that bound is tightened by the
excess and the answer refined again on the search's own grid (twice at most). A run that
enforced limits and whose answer is still outside them says so (its search info's
``fallback``), and reports the start instead when the start is within them; a run that
enforced none reports its answer, checked (it may break a rating it was not asked to keep). The record is built from the reported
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
from jaxpallet.model.limits import Bounds, LimitsSpec, check_peaks
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Boundary, Task
from jaxpallet.plan.assess import Measures, assess, measure, record_of
from jaxpallet.plan.runs import RunPlan
from jaxpallet.records import LIMITS, Fallback, Feasibility, RunRecord, Timing
from jaxpallet.search.evolution import SearchSpec
from jaxpallet.search.layout import DEFAULT_LAYOUT, PopulationLayout
from jaxpallet.search.method import Searched, prefetch_method, refine_info, run_method
from jaxpallet.search.problem import Problem, fit_problem, fitness, make_problem, polynomial_starts, resampled, total_energy
from jaxpallet.search.refine import run_refine

TIGHTENINGS = 2
"""Times at most that a run tightens the bounds its dense check found broken and refines again."""


def problem_of(
    plan: RunPlan, robot: Robot, task: Task, layout: PopulationLayout = DEFAULT_LAYOUT, boundary: Boundary | None = None
) -> Problem:
    """The search problem of a Fourier plan: its order, grid, limits and objective;
    ``boundary``: the task's joint angles at S0 and Sf (None: by inverse kinematics)."""
    settings = {"samples": plan.samples, "synthesis": plan.synthesis, "scale_power": plan.scale_power, "cell": plan.cell}
    return make_problem(robot, task, plan.M, layout=layout, limits=plan.limits, energy=plan.energy, boundary=boundary, **settings)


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
    :func:`~jaxpallet.search.problem.polynomial_starts`): under limits the one within them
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
    best = min(range(len(laws)), key=lambda k: (not seen[k].feasibility.feasible, seen[k].total))
    return Start(z[best], laws[best], seen[best].total)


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
        new[k] = jnp.asarray(np.where(broken, bound * (1.0 + 0.25 * spec.tolerance) / np.maximum(ratio, 1.0), bound))
    problem = problem.replace(bounds=Bounds(**new))
    clear = checked.limits.get("clearance")
    if clear is not None and problem.clearance and clear.ratio[0] > 1.0 + spec.tolerance:
        lacking = float(clear.bound[0]) - float(clear.peak[0])
        margin = np.asarray(problem.cell.margin) + lacking * (1.0 + 0.25 * spec.tolerance)
        problem, changed = problem.replace(cell=problem.cell.replace(margin=margin)), True
    return problem if changed else None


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


def checked(plan: RunPlan, problem: Problem, z: np.ndarray) -> Checked:
    """Measure a decision vector once (:func:`~jaxpallet.plan.assess.measure`): what its
    record reports and its feasibility on the dense grid."""
    measures, grid = measure(plan, z=z, problem=problem)
    T = float(problem.family.duration)
    peaks = check_peaks(problem.robot, plan.limits, problem.q0, problem.qf, T, measures.peaks, grid, plan.cell)
    return Checked(np.asarray(z), measures, grid, peaks)


def within_limits(problem: Problem, z0: jax.Array, searched: Searched, plan: RunPlan) -> tuple[Searched, Checked]:
    """A search's answer checked on the dense grid: where an enforced bound breaks between
    the search's samples, tightened and refined again on the search's own grid (up to
    :data:`TIGHTENINGS` times); an answer of a search that enforced limits and is still
    outside them is replaced by the start when the start is within them. Returns the search (its info says how many tightenings
    ran and what was reported) and the reported answer's measures."""
    spec, search = plan.limits, plan.search
    info, timing = searched.info, searched.time
    best = checked(plan, problem, searched.z)
    target = resampled(problem, search.grid_for(problem.family.bucket, problem.grid.size))
    while not best.feasibility.feasible and search.refine is not None and problem.constrained and info.tightenings < TIGHTENINGS:
        tightened = tighten(target, best.feasibility, spec)
        if tightened is None:
            break
        target = tightened
        result, t = run_refine(search.refine, target, jnp.asarray(best.z))
        timing = timing + t
        info = dataclasses.replace(
            info, tightenings=info.tightenings + 1, evaluations=info.evaluations + refine_info(result, True).evaluations
        )
        candidate = checked(plan, problem, np.asarray(result.best))
        if candidate.feasibility.worst.ratio < best.feasibility.worst.ratio or candidate.feasibility.feasible:
            best = candidate
    if not best.feasibility.feasible and problem.constrained:  # (a search that enforced nothing reports its answer)
        start = checked(plan, problem, np.asarray(z0))
        if start.feasibility.feasible:
            return Searched(start.z, dataclasses.replace(info, fallback=Fallback.START), timing), start
        info = dataclasses.replace(info, fallback=Fallback.INFEASIBLE)
    return Searched(best.z, info, timing), best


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
        problem = problem_of(plan, robot, task, layout, boundary)
        spec = plan.search if progress else plan.search.quiet()
        if searched is None:
            prefetch_method(spec, problem)  # the search's programs compile while the start is found
        begin = start_point(robot, task, problem, plan.search, plan) if start is None else Start(np.asarray(start), started_from)
        z0 = jnp.asarray(begin.z)
        if searched is None:
            searched = run_method(spec, problem, z0, plan.seed, label=label or plan.name)
        searched, answer = within_limits(problem, z0, searched, plan)
        energy = begin.energy if begin.energy is not None else float(total_energy(problem, z0))
        info = dataclasses.replace(searched.info, started_from=begin.name, start_energy=energy)
        record = record_of(
            plan,
            robot,
            task,
            answer.measures,
            answer.grid,
            problem=problem,
            info=info,
            time=searched.time,
            boundary=(problem.q0, problem.qf),
        )
    timing = record.time.compiled(log)
    return dataclasses.replace(record, time=dataclasses.replace(timing, wall_s=time.perf_counter() - t_start)), answer.z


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
