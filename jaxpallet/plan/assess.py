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
import numpy as np

from jaxpallet._pytree import pytree_dataclass
from jaxpallet.model.drive import drive_energy
from jaxpallet.model.dynamics import torque_terms
from jaxpallet.model.energy import Power, energy_from_power, power_terms
from jaxpallet.model.friction import moving_joints
from jaxpallet.model.geometry import CellArrays
from jaxpallet.model.joints import as_joints, stack_joints
from jaxpallet.model.kinematics import forward_kinematics, inverse_kinematics
from jaxpallet.model.limits import LimitsSpec, check_peaks, clearance_peaks, motion_peaks, peaks_of, range_peaks, trapezoid_weights
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task, joint_boundary
from jaxpallet.motion.grid import TimeGrid
from jaxpallet.motion.polynomial import detoured, law_index, polynomial
from jaxpallet.motion.sampled import jerk_measures, summary_of
from jaxpallet.motion.synthesis import EMPTY_BASIS, synthesize, with_wrist
from jaxpallet.motion.synthesis import boundary_error as family_boundary_error
from jaxpallet.motion.synthesis import dense as dense_series
from jaxpallet.plan.runs import RunPlan
from jaxpallet.records import DriveEnergy, Energy, Feasibility, RunRecord, SearchInfo, Timing
from jaxpallet.search.problem import Problem, coefficients
from jaxpallet.search.programs import compiled, prefetch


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


def _measured(
    robot: Robot,
    payload: jax.Array,
    efficiency: jax.Array,
    duration: jax.Array,
    grids: tuple,
    weights: tuple[jax.Array, jax.Array],
    t_dense: jax.Array,
    q_dense: jax.Array,
    boundary: jax.Array,
    cell: CellArrays | None,
) -> Measures:
    """The :class:`Measures` of a motion of ``duration`` sampled on three grids, ``grids`` =
    (q, q̇, q̈, jerk) of joints 1-3 on each: the report grid (quadrature ``weights[0]``), twice its
    samples (``weights[1]``) and the dense grid at times ``t_dense`` (the trapezoid rule;
    ``q_dense`` (K, 4), with the wrist, for the ranges and the clearance).

    The model runs once over all three grids' samples side by side, and every measure is a
    weighted sum or a masked peak over them (a grid's quadrature weights, zero on the
    others'): XLA makes one loop of it, with one copy of the model in the program. A joint
    that holds still on a grid has no friction there."""
    sizes = [g[0].shape[0] for g in grids]
    where = lambda i, w: jnp.concatenate([w if j == i else jnp.zeros((k,)) for j, k in enumerate(sizes)])
    w_report, w_twice = where(0, weights[0]), where(1, weights[1])
    w_dense = where(2, trapezoid_weights(t_dense))
    on_report, on_dense_grid = (where(i, jnp.ones((sizes[i],))) > 0.5 for i in (0, 2))
    moving = jnp.concatenate([jnp.broadcast_to(moving_joints(g[1]), (k, 3)) for g, k in zip(grids, sizes, strict=True)])
    q, qd, qdd, jerk = (jnp.concatenate([g[i] for g in grids]) for i in range(4))

    def sample(a, b, c, m):
        a, b, c = as_joints(a), as_joints(b), as_joints(c)
        tau = torque_terms(robot, a, b, c, payload=payload, moving=m)
        powers = power_terms(robot, tau["total"], tau["friction"], b)
        return stack_joints(tau["total"]), {k: stack_joints(v) for k, v in powers.items()}

    tau, p = jax.vmap(sample)(q, qd, qdd, moving)
    p = Power(**p)
    all_samples = TimeGrid(t=jnp.zeros_like(w_report), weights=w_report)
    peak, rms = jerk_measures(grids[0][3], weights[0])
    peaks = {**peaks_of(robot, qd, tau, jerk, w_dense, duration, mask=on_dense_grid), **range_peaks(q_dense)}
    if cell is not None:
        peaks = {**peaks, **clearance_peaks(cell, q_dense, forward_kinematics(robot, q_dense)[:, :3])}
    return Measures(
        energy=energy_from_power(all_samples, p),
        total_2n=jnp.sum(energy_from_power(all_samples.replace(weights=w_twice), p).total),
        drive=drive_energy(all_samples, p, efficiency, mask=on_report),
        jerk_peak=peak,
        jerk_rms=rms,
        boundary_error=boundary,
        peaks=peaks,
    )


@partial(jax.jit, static_argnames="dense")
def fourier_measures(problem: Problem, z: jax.Array, dense: int) -> Measures:
    """The :class:`Measures` of a Fourier decision vector: on the problem's grid, on twice
    its samples, and on the dense grid of ``dense`` cells (and both ends), the model once
    over all of them (:func:`_measured`)."""
    fam, N = problem.family, problem.grid.size
    c = coefficients(problem, z)
    report = synthesize(fam, problem.basis, c, N, problem.synthesis)
    twice = synthesize(fam, EMPTY_BASIS, c, 2 * N, "fft")
    t_dense, on_dense = dense_series(fam, c, dense)
    wrist = polynomial(problem.wrist, problem.q0[3:], problem.qf[3:], fam.duration, t_dense).q
    weights = (problem.grid.weights, TimeGrid.midpoint(fam.duration, 2 * N).weights)
    boundary = family_boundary_error(fam, z.reshape(3, -1), problem.q0[:3], problem.qf[:3])
    q_dense = jnp.concatenate([on_dense[0], wrist], axis=-1)
    return _measured(
        problem.robot,
        problem.payload,
        problem.efficiency,
        fam.duration,
        (report, twice, on_dense),
        weights,
        t_dense,
        q_dense,
        boundary,
        problem.cell,
    )


@partial(jax.jit, static_argnames=("samples", "dense"))
def polynomial_measures(
    robot: Robot,
    q0: jax.Array,
    qf: jax.Array,
    duration: jax.Array,
    payload: jax.Array,
    efficiency: jax.Array,
    law: jax.Array,
    samples: int,
    dense: int,
    bump: jax.Array,
    cell: CellArrays | None = None,
) -> Measures:
    """The :class:`Measures` of a polynomial law of a task (``law``: its
    :func:`~jaxpallet.motion.polynomial.law_index`, so that one program serves the 3-4-5
    and 4-5-6-7 laws), with a detour ``bump`` (4,) rad (zeros: none,
    :func:`~jaxpallet.motion.polynomial.detoured`), and with a ``cell`` the clearance on
    the dense grid (``dense`` equal steps, both ends included); the model once over all
    grids (:func:`_measured`)."""
    grid, twice = TimeGrid.midpoint(duration, samples), TimeGrid.midpoint(duration, 2 * samples)
    t_dense = jnp.linspace(0.0, duration, dense + 1)
    ends = jnp.stack([jnp.zeros(()), duration])
    sizes = (samples, 2 * samples, dense + 1, 2)
    m = detoured(law, q0, qf, duration, jnp.concatenate([grid.t, twice.t, t_dense, ends]), bump)
    cut = np.cumsum(sizes)[:-1].tolist()
    on_report, on_twice, on_dense, at_ends = zip(*(jnp.split(x, cut) for x in (m.q, m.qd, m.qdd, m.jerk)), strict=True)
    boundary = jnp.max(
        jnp.stack([jnp.max(jnp.abs(at_ends[0] - jnp.stack([q0, qf]))), jnp.max(jnp.abs(at_ends[1])), jnp.max(jnp.abs(at_ends[2]))])
    )
    arms = lambda g: tuple(x[:, :3] for x in g)
    grids = (arms(on_report), arms(on_twice), arms(on_dense))
    return _measured(robot, payload, efficiency, duration, grids, (grid.weights, twice.weights), t_dense, on_dense[0], boundary, cell)


@jax.jit
def _middle_lifted(robot: Robot, law: jax.Array, q0: jax.Array, qf: jax.Array, duration: jax.Array, height: jax.Array):
    """A polynomial law's joints at the middle of the move and the tool's pose there lifted
    by ``height``: one program for both laws (``law``: their index)."""
    q_mid = polynomial(law, q0, qf, duration, jnp.reshape(0.5 * duration, (1,))).q[0]
    return q_mid, forward_kinematics(robot, q_mid) + jnp.stack([0.0, 0.0, height, 0.0])


def detour_bump(robot: Robot, law: str, q0: jax.Array, qf: jax.Array, duration: float, height: float) -> np.ndarray:
    """The detour (4,) rad that lifts a polynomial law's tool by ``height`` m at the middle
    of the move (the same waist and yaw: only the arm joints change).

    Raises:
      UnreachablePoseError: the lifted pose is out of reach."""
    f64 = lambda x: jnp.asarray(x, dtype=jnp.float64)
    q_mid, pose = _middle_lifted(robot, law_index(law), f64(q0), f64(qf), f64(duration), f64(height))
    return np.asarray(inverse_kinematics(robot, pose)) - np.asarray(q_mid)


def measures_program(dense: int):
    """``(problem, z) -> Measures`` of a Fourier decision vector, with the dense grid of
    ``dense`` cells (:func:`fourier_measures`), as a program to compile
    (:func:`jaxpallet.search.programs.compiled`)."""
    return lambda problem, z: fourier_measures(problem, z, dense=dense)


def dense_cells(plan: RunPlan, problem: Problem) -> int:
    """The cells of a Fourier run's dense grid: ``limits.dense_factor`` x its report grid."""
    return plan.limits.dense_factor * problem.grid.size


def prefetch_measures(plan: RunPlan, problem: Problem, z: jax.Array) -> None:
    """Start compiling a Fourier run's measures in the background (while it searches)."""
    prefetch(measures_program, (dense_cells(plan, problem),), problem, jnp.asarray(z))


def measure(
    plan: RunPlan,
    robot: Robot | None = None,
    task: Task | None = None,
    z: jax.Array | None = None,
    problem: Problem | None = None,
    boundary: tuple[jax.Array, jax.Array] | None = None,
) -> tuple[Measures, int]:
    """The :class:`Measures` (host arrays) of a plan's motion (a polynomial law of the
    task, with its detour if the plan has one, or decision vector ``z`` of ``problem``, the
    Fourier family on the run's grid) and the dense grid's size; ``boundary``: the task's
    joint angles at S0 and Sf (None: by inverse kinematics)."""
    spec = plan.limits
    if plan.polynomial:
        q0, qf = joint_boundary(robot, task) if boundary is None else boundary
        dense = spec.dense_factor * plan.samples
        args = (task.duration, task.payload, jnp.asarray(plan.energy.efficiency))
        bump = jnp.asarray(detour_bump(robot, plan.law, q0, qf, float(task.duration), plan.detour)) if plan.detour else jnp.zeros_like(q0)
        cell = None if plan.cell is None else plan.cell.arrays()
        law = law_index(plan.law)
        m = polynomial_measures(robot, q0, qf, *args, law=law, samples=plan.samples, dense=dense, bump=bump, cell=cell)
        return jax.device_get(m), dense + 1
    dense = dense_cells(plan, problem)
    program = compiled(measures_program, (dense,), problem, jnp.asarray(z))
    return jax.device_get(program(problem, jnp.asarray(z))), dense + 2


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
    feasibility: Feasibility | None = None,
) -> RunRecord:
    """The :class:`~jaxpallet.records.RunRecord` of a plan's motion from its
    :class:`Measures` (host arrays; the dense grid of ``grid`` samples), what its search
    did (``info``) and the time it took; ``boundary``: the task's joint angles at S0 and Sf
    (None: by inverse kinematics); ``feasibility``: the measures' check against the plan's
    limits when the caller has it already (a checked answer's; None: checked here)."""
    if feasibility is None:
        q0, qf = joint_boundary(robot, task) if boundary is None else boundary
        feasibility = check_peaks(robot, plan.limits, q0, qf, float(task.duration), measures.peaks, grid, plan.cell)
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
    boundary: tuple[jax.Array, jax.Array] | None = None,
) -> RunRecord:
    """The :class:`~jaxpallet.records.RunRecord` of a plan's motion: a polynomial law, or
    the decision vector ``z`` of ``problem`` (the Fourier family on the grid the record
    reports on), with what its search did (``info``; None: nothing was searched) and the
    time it took (``started``: the ``time.perf_counter()`` at which the run began, for its
    wall time); ``boundary``: the task's joint angles at S0 and Sf (None: the problem's,
    else by inverse kinematics)."""
    if boundary is None and problem is not None:
        boundary = (problem.q0, problem.qf)
    if boundary is None:
        boundary = joint_boundary(robot, task)
    measures, grid = measure(plan, robot, task, z, problem, boundary)
    record = record_of(plan, robot, task, measures, grid, problem=problem, info=info, time=time, boundary=boundary)
    if started is None:
        return record
    return dataclasses.replace(record, time=dataclasses.replace(record.time, wall_s=perf_counter() - started))


__all__ = [
    "Measures",
    "assess",
    "dense_cells",
    "dense_peaks",
    "feasibility",
    "fourier_measures",
    "measure",
    "measures_program",
    "polynomial_measures",
    "prefetch_measures",
    "record_of",
]
