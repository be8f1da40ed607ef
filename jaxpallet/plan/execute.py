"""Executing one run: the 3-4-5 law, or a search over the Fourier family, and its record."""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import jax.numpy as jnp
import numpy as np

from jaxpallet.model.baseline import poly345_baseline
from jaxpallet.model.energy import power
from jaxpallet.model.kinematics import forward_kinematics
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task, joint_boundary
from jaxpallet.motion.grid import TimeGrid
from jaxpallet.motion.polynomial import poly345
from jaxpallet.motion.sampled import Motion, jerk_summary
from jaxpallet.plan.runs import RunPlan
from jaxpallet.search import problem as P
from jaxpallet.search.layout import DEFAULT_LAYOUT, PopulationLayout
from jaxpallet.search.method import run_method


@dataclasses.dataclass
class RunOutput:
    """A finished run: its record (for results.json) and the series behind the figures."""

    record: dict[str, Any]
    series: dict[str, np.ndarray]


def motion_series(robot: Robot, grid: TimeGrid, m: Motion, payload) -> dict[str, np.ndarray]:
    """Time series of a motion for the figures: q, q̇, q̈, jerk, powers and the tool path."""
    p = power(robot, m.q[:, :3], m.qd[:, :3], m.qdd[:, :3], payload=payload)
    pose = forward_kinematics(robot, m.q)
    return {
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


def _common_record(plan: RunPlan) -> dict[str, Any]:
    s = plan.search
    return {
        "name": plan.name,
        "law": plan.law,
        "M": plan.M,
        "samples": plan.samples,
        "seed": plan.seed,
        "search": None if s is None else dataclasses.asdict(s),
    }


def execute_poly345(plan: RunPlan, robot: Robot, task: Task) -> tuple[RunOutput, None]:
    """The 3-4-5 law of the task (nothing to search)."""
    t0 = time.perf_counter()
    base = poly345_baseline(robot, task, plan.samples)
    e = base.energy
    wall = time.perf_counter() - t0
    q0, qf = joint_boundary(robot, task)
    ends = poly345(q0, qf, task.duration, jnp.stack([jnp.zeros(()), task.duration]))
    boundary = max(
        float(jnp.max(jnp.abs(ends.q - jnp.stack([q0, qf])))), float(jnp.max(jnp.abs(ends.qd))), float(jnp.max(jnp.abs(ends.qdd)))
    )
    record = {
        **_common_record(plan),
        "energy": e.record(),
        "jerk": jerk_summary(base.motion.jerk, base.grid.weights),
        "boundary_error": boundary,
        "evaluations": 1,
        "time": {"compile_s": 0.0, "run_s": wall, "wall_s": wall},
    }
    return RunOutput(record, motion_series(robot, base.grid, base.motion, task.payload)), None


def execute_fourier(
    plan: RunPlan,
    robot: Robot,
    task: Task,
    z: np.ndarray | None = None,
    label: str = "",
    layout: PopulationLayout = DEFAULT_LAYOUT,
) -> tuple[RunOutput, np.ndarray]:
    """Search (or, with ``z`` given, only re-evaluate) a Fourier run."""
    t_start = time.perf_counter()
    settings = {"samples": plan.samples, "synthesis": plan.synthesis, "scale_power": plan.scale_power}
    problem = P.make_problem(robot, task, plan.M, layout=layout, **settings)
    spec = plan.search
    search_info: dict[str, Any] = {}
    if z is None:
        z0 = P.poly345_start(robot, task, problem) if spec.init == "poly345" else jnp.zeros(problem.dim)
        z, search_info = run_method(spec, problem, z0, plan.seed, label=label or plan.name)
        search_info["strategy"] = spec.resolved_strategy(problem.dim)
        search_info["start_energy"] = float(jnp.sum(P.trajectory_energy(problem, z0).total))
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
        "jerk": jerk_summary(m.jerk, problem.grid.weights),
        "boundary_error": P.boundary_error(problem, z),
        "quadrature_change_at_2N": abs(e_fine - total) / total,
        **{k: v for k, v in search_info.items() if k != "time"},
        "time": search_info.get("time", {"compile_s": 0.0, "run_s": 0.0}),
    }
    record["time"]["wall_s"] = time.perf_counter() - t_start
    return RunOutput(record, motion_series(robot, problem.grid, m, task.payload)), np.asarray(z)


def execute(
    plan: RunPlan,
    robot: Robot,
    task: Task,
    z: np.ndarray | None = None,
    label: str = "",
    layout: PopulationLayout = DEFAULT_LAYOUT,
) -> tuple[RunOutput, np.ndarray | None]:
    """Run (or re-evaluate) a plan: its output and decision vector (None for 3-4-5)."""
    if plan.law == "poly345":
        return execute_poly345(plan, robot, task)
    return execute_fourier(plan, robot, task, z, label, layout)
