"""Executing one run: a polynomial law, or a search over the Fourier family, its
feasibility on a dense grid, and its record.

A Fourier run starts from the better of the polynomial paths (3-4-5, 4-5-6-7; within the
limits first), searches, then checks its answer on a grid ``limits.dense_factor`` times
denser than its own. Where a peak between the search's samples breaks an enforced bound,
that bound is tightened by the excess and the answer refined again (twice at most). A run
whose answer is still outside the limits says so in its stop reason, and reports the
start instead when the start is within them.
"""

from __future__ import annotations

import dataclasses
import time
from functools import partial
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet.model import limits as L
from jaxpallet.model.baseline import polynomial_baseline
from jaxpallet.model.drive import bus_power, drive_energy
from jaxpallet.model.energy import power
from jaxpallet.model.kinematics import forward_kinematics
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task, joint_boundary
from jaxpallet.motion import synthesis as S
from jaxpallet.motion.grid import TimeGrid
from jaxpallet.motion.polynomial import polynomial
from jaxpallet.motion.sampled import Motion, jerk_summary
from jaxpallet.plan.runs import RunPlan
from jaxpallet.search import problem as P
from jaxpallet.search.evolution import SearchSpec
from jaxpallet.search.layout import DEFAULT_LAYOUT, PopulationLayout
from jaxpallet.search.method import run_method
from jaxpallet.search.refine import run_refine

TIGHTENINGS = 2
"""Times at most that a run tightens the bounds its dense check found broken and refines again."""


@dataclasses.dataclass
class RunOutput:
    """A finished run: its record (for results.json) and the series behind the figures."""

    record: dict[str, Any]
    series: dict[str, np.ndarray]


def motion_series(robot: Robot, grid: TimeGrid, m: Motion, payload) -> dict[str, np.ndarray]:
    """Time series of a motion for the figures: q, q̇, q̈, jerk, powers (the bus's too) and
    the tool path."""
    p = power(robot, m.q[:, :3], m.qd[:, :3], m.qdd[:, :3], payload=payload)
    pose = forward_kinematics(robot, m.q)
    return {
        "bus_power": np.asarray(bus_power(p)),
        "t": np.asarray(grid.t),
        "q": np.asarray(m.q),
        "qd": np.asarray(m.qd),
        "qdd": np.asarray(m.qdd),
        "jerk": np.asarray(m.jerk),
        "mechanical_power": np.asarray(p.mechanical),
        "dissipation_power": np.asarray(p.dissipation),
        "total_power": np.asarray(p.total),
        "tool": np.asarray(pose[:, :3]),
    }


def drive_record(robot: Robot, grid: TimeGrid, m: Motion, payload, efficiency: float) -> dict[str, float]:
    """The drive-level accountings of a sampled motion (:mod:`jaxpallet.model.drive`)."""
    p = power(robot, m.q[:, :3], m.qd[:, :3], m.qdd[:, :3], payload=payload)
    return drive_energy(grid, p, efficiency).record(efficiency)


def _common_record(plan: RunPlan) -> dict[str, Any]:
    s = plan.search
    return {
        "name": plan.name,
        "law": plan.law,
        "M": plan.M,
        "samples": plan.samples,
        "seed": plan.seed,
        "search": None if s is None else dataclasses.asdict(s),
        "boundary_jerk": plan.limits.boundary_jerk,
    }


def polynomial_check(robot: Robot, task: Task, law: str, spec: L.LimitsSpec, report_samples: int) -> dict[str, Any]:
    """The feasibility record of a polynomial law of the task, on the dense grid."""
    q0, qf = joint_boundary(robot, task)
    t = jnp.asarray(L.dense_times(float(task.duration), report_samples, spec))
    return L.check(robot, spec, q0, qf, float(task.duration), t, polynomial(law, q0, qf, task.duration, t), task.payload)


def fourier_check(problem: P.Problem, z: jax.Array, spec: L.LimitsSpec, report_samples: int) -> dict[str, Any]:
    """The feasibility record of a Fourier decision vector, on the dense grid (the midpoints
    of ``dense_factor`` x ``report_samples`` cells, and both ends)."""
    t, m = _dense_motion(problem, jnp.asarray(z), spec.dense_factor * report_samples)
    T = float(problem.family.duration)
    return L.check(problem.robot, spec, problem.q0, problem.qf, T, t, m, problem.payload)


@partial(jax.jit, static_argnums=2)
def _dense_motion(problem: P.Problem, z: jax.Array, n: int) -> tuple[jax.Array, Motion]:
    t, joints = S.dense(problem.family, P.coefficients(problem, z), n)
    return t, S.with_wrist(joints, problem.q0, problem.qf, problem.family.duration, t, problem.wrist)


def execute_polynomial(plan: RunPlan, robot: Robot, task: Task) -> tuple[RunOutput, None]:
    """A polynomial law of the task (3-4-5 or 4-5-6-7: nothing to search)."""
    t0 = time.perf_counter()
    base = polynomial_baseline(robot, task, plan.samples, plan.law)
    e = base.energy
    wall = time.perf_counter() - t0
    q0, qf = joint_boundary(robot, task)
    ends = polynomial(plan.law, q0, qf, task.duration, jnp.stack([jnp.zeros(()), task.duration]))
    boundary = max(
        float(jnp.max(jnp.abs(ends.q - jnp.stack([q0, qf])))), float(jnp.max(jnp.abs(ends.qd))), float(jnp.max(jnp.abs(ends.qdd)))
    )
    limits = polynomial_check(robot, task, plan.law, plan.limits, plan.samples)
    record = {
        **_common_record(plan),
        "energy": e.record(),
        "drive": drive_record(robot, base.grid, base.motion, task.payload, plan.energy.efficiency),
        "jerk": jerk_summary(base.motion.jerk, base.grid.weights),
        "boundary_error": boundary,
        "limits": limits,
        "feasible": limits["feasible"],
        "evaluations": 1,
        "time": {"compile_s": 0.0, "run_s": wall, "wall_s": wall},
    }
    return RunOutput(record, motion_series(robot, base.grid, base.motion, task.payload)), None


def start_point(robot: Robot, task: Task, problem: P.Problem, spec: SearchSpec) -> jax.Array:
    """Where a search starts: z = 0 (``init: particular``), or the better polynomial path
    (3-4-5, 4-5-6-7; 4-5-6-7 only with zero boundary jerk) by the problem's fitness, so a
    path within the limits is preferred."""
    if spec.init == "particular":
        return jnp.zeros(problem.dim)
    laws = ("poly4567",) if problem.family.zero_jerk else ("poly345", "poly4567")
    starts = [P.polynomial_start(robot, task, problem, law) for law in laws]
    if not problem.constrained:
        return starts[0]
    values = [float(P.fitness(problem, z)) for z in starts]
    return starts[int(np.argmin(values))]


def tighten(problem: P.Problem, record: dict[str, Any], spec: L.LimitsSpec) -> P.Problem | None:
    """The problem with each enforced bound that the dense check found broken (beyond the
    tolerance) cut by its excess; None when nothing enforced is broken."""
    changed, new = False, {}
    for k in L.LIMITS:
        ratio = np.asarray(record["limits"][k]["ratio"])
        bound = np.asarray(getattr(problem.bounds, k))
        broken = (ratio > 1.0 + spec.tolerance) & np.isfinite(bound)  # finite: enforced
        changed |= bool(np.any(broken))
        new[k] = jnp.asarray(np.where(broken, bound * (1.0 + 0.25 * spec.tolerance) / np.maximum(ratio, 1.0), bound))
    return problem.replace(bounds=L.Bounds(**new)) if changed else None


def execute_fourier(
    plan: RunPlan,
    robot: Robot,
    task: Task,
    z: np.ndarray | None = None,
    label: str = "",
    layout: PopulationLayout = DEFAULT_LAYOUT,
    start: np.ndarray | None = None,
    searched: tuple[np.ndarray, dict[str, Any]] | None = None,
) -> tuple[RunOutput, np.ndarray]:
    """Search (or, with ``z`` given, only re-evaluate) a Fourier run; ``start`` (a decision
    vector of the same family) replaces the polynomial start (a warm start).

    ``searched``: the (answer, search info) of a search from ``start`` that ran elsewhere
    (batched with other tasks, :mod:`jaxpallet.plan.batch`): it is checked, tightened if
    need be and recorded as if this run had searched it."""
    t_start = time.perf_counter()
    settings = {
        "samples": plan.samples,
        "synthesis": plan.synthesis,
        "scale_power": plan.scale_power,
        "limits": plan.limits,
        "energy": plan.energy,
    }
    problem = P.make_problem(robot, task, plan.M, layout=layout, **settings)
    spec = plan.search
    search_info: dict[str, Any] = {}
    if z is None:
        z0 = start_point(robot, task, problem, spec) if start is None else jnp.asarray(start)
        if searched is None:
            z, search_info = run_method(spec, problem, z0, plan.seed, label=label or plan.name)
        else:
            z, search_info = searched
        z, checked = _within_limits(problem, z0, z, plan, search_info)
        search_info.update(
            strategy=spec.resolved_strategy(problem.dim), start_energy=float(jnp.sum(P.trajectory_energy(problem, z0).total))
        )
    else:
        checked = fourier_check(problem, z, plan.limits, plan.samples)
    z = jnp.asarray(z)
    e = P.trajectory_energy(problem, z)
    m = P.motion(problem, z)
    # Quadrature check: the same motion with twice the samples.
    fine = P.make_problem(robot, task, plan.M, **{**settings, "samples": 2 * plan.samples})
    e_fine = float(jnp.sum(P.trajectory_energy(fine, z).total))
    total = float(jnp.sum(e.total))
    record = {
        **_common_record(plan),
        "decision_dim": problem.dim,
        "synthesis": problem.synthesis,
        "energy": e.record(),
        "drive": P.trajectory_drive(problem, z).record(plan.energy.efficiency),
        "jerk": jerk_summary(m.jerk, problem.grid.weights),
        "boundary_error": P.boundary_error(problem, z),
        "quadrature_change_at_2N": abs(e_fine - total) / total,
        "limits": checked,
        "feasible": checked["feasible"],
        **{k: v for k, v in search_info.items() if k != "time"},
        "time": search_info.get("time", {"compile_s": 0.0, "run_s": 0.0}),
    }
    record["time"]["wall_s"] = time.perf_counter() - t_start
    return RunOutput(record, motion_series(robot, problem.grid, m, task.payload)), np.asarray(z)


def _within_limits(problem: P.Problem, z0: jax.Array, z: np.ndarray, plan: RunPlan, info: dict[str, Any]) -> tuple[np.ndarray, dict]:
    """Check a search's answer on the dense grid; tighten and refine again where a bound
    breaks between the search's samples; fall back to a start within the limits. Records
    what happened in ``info`` (stop_reason, tightenings) and returns (z, its record)."""
    checked = fourier_check(problem, z, plan.limits, plan.samples)
    refine = plan.search.refine
    info["tightenings"] = 0
    while not checked["feasible"] and refine is not None and problem.constrained and info["tightenings"] < TIGHTENINGS:
        tightened = tighten(problem, checked, plan.limits)
        if tightened is None:
            break
        problem = tightened
        result, timing = run_refine(refine, problem, jnp.asarray(z))
        info["tightenings"] += 1
        info["evaluations"] += int(result.evaluations)
        for k in ("compile_s", "run_s"):
            info["time"][k] += timing[k]
        candidate = np.asarray(result.best)
        candidate_check = fourier_check(problem, candidate, plan.limits, plan.samples)
        if candidate_check["worst"]["ratio"] < checked["worst"]["ratio"] or candidate_check["feasible"]:
            z, checked = candidate, candidate_check
    reason = info.get("stop_reason") or ("refined" if refine is not None else "")
    if not checked["feasible"]:
        start_check = fourier_check(problem, z0, plan.limits, plan.samples)
        if start_check["feasible"]:
            worst = checked["worst"]
            broken = f"{worst['limit']} ({worst['ratio']:.4g} x)"
            info["stop_reason"] = f"{reason}; the answer breaks {broken}: the start, within the limits, is reported"
            return np.asarray(z0), start_check
        worst = checked["worst"]
        info["stop_reason"] = f"{reason}; infeasible: {worst['limit']} of the {worst['joint']} at {worst['ratio']:.4g} x its bound"
    return np.asarray(z), checked


def execute(
    plan: RunPlan,
    robot: Robot,
    task: Task,
    z: np.ndarray | None = None,
    label: str = "",
    layout: PopulationLayout = DEFAULT_LAYOUT,
    start: np.ndarray | None = None,
) -> tuple[RunOutput, np.ndarray | None]:
    """Run (or re-evaluate) a plan: its output and decision vector (None for a polynomial);
    ``start``: a warm start for a Fourier search."""
    if plan.polynomial:
        return execute_polynomial(plan, robot, task)
    return execute_fourier(plan, robot, task, z, label, layout, start)
