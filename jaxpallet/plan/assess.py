"""Assessing a motion: everything a run reports, computed by one compiled program and put
into one :class:`~jaxpallet.records.RunRecord`.

Every caller (a single run, the sweep, a batch, a pallet, the online planner) calls
:func:`assess`. What it measures (:class:`Measures`): the energies on the run's grid (eq
54-58), the total again on twice the samples (the quadrature check), the drive-level
accountings, peak and RMS jerk, the largest violation of the boundary constraints, and the
peak of every limited quantity on the dense grid (``limits.dense_factor`` times the run's
grid, both ends included); then the feasibility against the robot's limits
(:func:`jaxpallet.model.limits.check_peaks`).
"""

from __future__ import annotations

import dataclasses
from functools import partial
from time import perf_counter

import jax
import jax.numpy as jnp

from jaxpallet._pytree import pytree_dataclass
from jaxpallet.model.drive import drive_energy
from jaxpallet.model.energy import energy, power
from jaxpallet.model.limits import LimitsSpec, check_peaks, motion_peaks
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task, joint_boundary
from jaxpallet.motion.grid import TimeGrid
from jaxpallet.motion.polynomial import polynomial
from jaxpallet.motion.sampled import jerk_measures, summary_of
from jaxpallet.motion.synthesis import EMPTY_BASIS, with_wrist
from jaxpallet.motion.synthesis import boundary_error as family_boundary_error
from jaxpallet.motion.synthesis import dense as dense_series
from jaxpallet.plan.runs import RunPlan
from jaxpallet.records import DriveEnergy, Energy, Feasibility, RunRecord, SearchInfo, Timing
from jaxpallet.search.problem import Problem, coefficients, motion, total_energy, trajectory_drive, trajectory_energy


@pytree_dataclass
class Measures:
    """What a run's record says of its motion, as arrays: energies on the grid, the total
    on twice the samples, the drive accountings, peak and RMS jerk (3,), the boundary
    error, and the peaks of the limited quantities on the dense grid (3,) each."""

    energy: Energy
    total_2n: jax.Array
    drive: DriveEnergy
    jerk_peak: jax.Array
    jerk_rms: jax.Array
    boundary_error: jax.Array
    peaks: dict[str, jax.Array]


def doubled(problem: Problem) -> Problem:
    """The same problem on a midpoint grid of twice the samples (FFT synthesis: no basis to
    build), for the quadrature check."""
    grid = TimeGrid.midpoint(problem.family.duration, 2 * problem.grid.size)
    return problem.replace(grid=grid, basis=EMPTY_BASIS, synthesis="fft")


def _dense_peaks(problem: Problem, z: jax.Array, dense: int) -> dict[str, jax.Array]:
    t, joints = dense_series(problem.family, coefficients(problem, z), dense)
    m = with_wrist(joints, problem.q0, problem.qf, problem.family.duration, t, problem.wrist)
    return motion_peaks(problem.robot, t, m, problem.payload)


dense_peaks = jax.jit(_dense_peaks, static_argnames="dense")
"""The peaks of the limited quantities (:func:`jaxpallet.model.limits.motion_peaks`) of a
decision vector on the dense grid: the midpoints of ``dense`` equal cells and both ends."""


def feasibility(problem: Problem, z: jax.Array, spec: LimitsSpec) -> Feasibility:
    """A decision vector against every limit, on the grid ``spec.dense_factor`` times
    denser than the problem's."""
    dense = spec.dense_factor * problem.grid.size
    peaks = jax.device_get(dense_peaks(problem, jnp.asarray(z), dense=dense))
    return check_peaks(problem.robot, spec, problem.q0, problem.qf, float(problem.family.duration), peaks, dense + 2)


@partial(jax.jit, static_argnames="dense")
def fourier_measures(problem: Problem, z: jax.Array, dense: int) -> Measures:
    """The :class:`Measures` of a Fourier decision vector: on the problem's grid, on twice
    its samples, and on the dense grid of ``dense`` cells (and both ends)."""
    m = motion(problem, z)
    peak, rms = jerk_measures(m.jerk, problem.grid.weights)
    return Measures(
        energy=trajectory_energy(problem, z),
        total_2n=total_energy(doubled(problem), z),
        drive=trajectory_drive(problem, z),
        jerk_peak=peak,
        jerk_rms=rms,
        boundary_error=family_boundary_error(problem.family, z.reshape(3, -1), problem.q0[:3], problem.qf[:3]),
        peaks=_dense_peaks(problem, z, dense),
    )


@partial(jax.jit, static_argnames=("law", "samples", "dense"))
def polynomial_measures(
    robot: Robot,
    q0: jax.Array,
    qf: jax.Array,
    duration: jax.Array,
    payload: jax.Array,
    efficiency: jax.Array,
    law: str,
    samples: int,
    dense: int,
) -> Measures:
    """The :class:`Measures` of a polynomial law (3-4-5 or 4-5-6-7) of a task."""

    def on(grid: TimeGrid):
        m = polynomial(law, q0, qf, duration, grid.t)
        return m, energy(robot, grid, m.q, m.qd, m.qdd, payload=payload)

    grid = TimeGrid.midpoint(duration, samples)
    m, e = on(grid)
    p = power(robot, m.q[:, :3], m.qd[:, :3], m.qdd[:, :3], payload=payload)
    peak, rms = jerk_measures(m.jerk, grid.weights)
    ends = polynomial(law, q0, qf, duration, jnp.stack([jnp.zeros(()), duration]))
    boundary = jnp.max(jnp.stack([jnp.max(jnp.abs(ends.q - jnp.stack([q0, qf]))), jnp.max(jnp.abs(ends.qd)), jnp.max(jnp.abs(ends.qdd))]))
    t = jnp.linspace(0.0, duration, dense + 1)
    return Measures(
        energy=e,
        total_2n=jnp.sum(on(TimeGrid.midpoint(duration, 2 * samples))[1].total),
        drive=drive_energy(grid, p, efficiency),
        jerk_peak=peak,
        jerk_rms=rms,
        boundary_error=boundary,
        peaks=motion_peaks(robot, t, polynomial(law, q0, qf, duration, t), payload),
    )


def measure(plan: RunPlan, robot: Robot, task: Task, z: jax.Array | None = None, problem: Problem | None = None) -> tuple[Measures, int]:
    """The :class:`Measures` of a plan's motion (a polynomial law, or decision vector ``z``
    of ``problem``, the Fourier family on the run's grid) and the dense grid's size."""
    spec = plan.limits
    if plan.polynomial:
        q0, qf = joint_boundary(robot, task)
        dense = spec.dense_factor * plan.samples
        args = (task.duration, task.payload, jnp.asarray(plan.energy.efficiency))
        return polynomial_measures(robot, q0, qf, *args, law=plan.law, samples=plan.samples, dense=dense), dense + 1
    dense = spec.dense_factor * problem.grid.size
    return fourier_measures(problem, jnp.asarray(z), dense=dense), dense + 2


def record_of(
    plan: RunPlan,
    robot: Robot,
    task: Task,
    measures: Measures,
    grid: int,
    *,
    problem: Problem | None = None,
    info: SearchInfo | None = None,
    time: Timing | None = None,
    boundary: tuple[jax.Array, jax.Array] | None = None,
) -> RunRecord:
    """The :class:`~jaxpallet.records.RunRecord` of a plan's motion from its
    :class:`Measures` (host arrays; the dense grid of ``grid`` samples), what its search
    did (``info``) and the time it took; ``boundary``: the task's joint angles at S0 and Sf
    (None: by inverse kinematics)."""
    q0, qf = joint_boundary(robot, task) if boundary is None else boundary
    feasibility: Feasibility = check_peaks(robot, plan.limits, q0, qf, float(task.duration), measures.peaks, grid)
    total = float(measures.energy.total.sum())
    return RunRecord(
        name=plan.name,
        law=plan.law,
        M=plan.M,
        samples=plan.samples,
        seed=plan.seed,
        search=None if plan.search is None else dataclasses.asdict(plan.search),
        boundary_jerk=plan.limits.boundary_jerk,
        scale_power=plan.scale_power,
        energy=measures.energy,
        drive=measures.drive,
        jerk=summary_of(measures.jerk_peak, measures.jerk_rms),
        boundary_error=float(measures.boundary_error),
        limits=feasibility,
        time=time or Timing(),
        decision_dim=None if problem is None else problem.dim,
        synthesis=None if problem is None else problem.synthesis,
        quadrature_change_at_2N=abs(float(measures.total_2n) - total) / total,
        search_info=info,
    )


def assess(
    plan: RunPlan,
    robot: Robot,
    task: Task,
    z: jax.Array | None = None,
    *,
    problem: Problem | None = None,
    info: SearchInfo | None = None,
    time: Timing | None = None,
    started: float | None = None,
) -> RunRecord:
    """The :class:`~jaxpallet.records.RunRecord` of a plan's motion: a polynomial law, or
    the decision vector ``z`` of ``problem`` (the Fourier family on the grid the record
    reports on), with what its search did (``info``; None: nothing was searched) and the
    time it took (``started``: the ``time.perf_counter()`` at which the run began, for its
    wall time)."""
    measures, grid = measure(plan, robot, task, z, problem)
    record = record_of(plan, robot, task, jax.device_get(measures), grid, problem=problem, info=info, time=time)
    if started is None:
        return record
    return dataclasses.replace(record, time=dataclasses.replace(record.time, wall_s=perf_counter() - started))


__all__ = ["Measures", "assess", "dense_peaks", "doubled", "feasibility", "fourier_measures", "measure", "polynomial_measures", "record_of"]
