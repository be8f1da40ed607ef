"""The search problem: one rest-to-rest task for the Fourier law of one order, as a pytree.

A :class:`Problem` bundles everything one evaluation needs: the robot, the constrained
Fourier family, the time grid and its synthesis basis, the boundary joint angles, and the
bounds its search must respect (:mod:`jaxpallet.model.limits`), set ``margin`` under the
robot's ratings (+inf for a limit not enforced, so one compiled program serves any set of
limits). Its builders: :func:`make_problem`, :func:`resampled` (another grid),
:func:`retarget` (another task of the same shapes), :func:`at_order` (another order);
:func:`carried` moves a decision vector between orders, :func:`motion` gives its q, q̇,
q̈, jerk. What is computed over a problem is in :mod:`jaxpallet.search.objective` (the
energy, the limits, the fitness), where searches start in :mod:`jaxpallet.search.starts`.

Shapes depend only on the family's bucket and the sample count, so a search compiles once
per (bucket, N), never per generation.

Decision vectors are flat, (3 · (2 M_b − 5),): joints 1-3, each its 2 M_b − 5 free values
(the wrist follows the 3-4-5 law and costs no energy in this model, §2.3).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet._pytree import pytree_dataclass
from jaxpallet.model.drive import PAPER, EnergySpec
from jaxpallet.model.geometry import Cell, CellArrays
from jaxpallet.model.limits import NONE as NO_LIMITS
from jaxpallet.model.limits import Bounds, LimitsSpec
from jaxpallet.model.limits import bounds as limit_bounds
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task, joint_boundary
from jaxpallet.motion.fourier import FourierFamily, embed, make_family, n_free, samples_for_order
from jaxpallet.motion.fourier import coefficients as family_coefficients
from jaxpallet.motion.grid import TimeGrid
from jaxpallet.motion.sampled import Motion
from jaxpallet.motion.synthesis import (
    EMPTY_BASIS,
    ONE_TRAJECTORY_FFT_ABOVE_M,
    SynthesisBasis,
    resolve_synthesis,
    synthesis_basis,
    synthesize,
    with_wrist,
)
from jaxpallet.motion.synthesis import boundary_error as family_boundary_error
from jaxpallet.spec import field


@pytree_dataclass
class Smoothing:
    """Widths that smooth the model for gradient-based search (0 would be exact).

    sign_width: sgn(ω) → tanh(ω / w), motor-shaft rad/s; abs_width: |P| → √(P² + w²) − w, W.
    """

    sign_width: jax.Array
    abs_width: jax.Array


@pytree_dataclass
class Problem:
    """One rest-to-rest task for the Fourier law of one order M (inside a bucket)."""

    robot: Robot
    family: FourierFamily
    basis: SynthesisBasis
    grid: TimeGrid
    q0: jax.Array  # (4,) joint angles at S0
    qf: jax.Array  # (4,) joint angles at Sf
    payload: jax.Array
    bounds: Bounds  # what the search must respect: the enforced bounds x (1 - margin); inf elsewhere
    slack: jax.Array  # a violation up to this counts as within the limits on the grid
    efficiency: jax.Array  # η of a regenerative supply (the regenerative accounting)
    cell: CellArrays | None = None  # obstacles to clear (None: none, the paper's task)
    synthesis: str = field(static=True, default="matmul")
    constrained: bool = field(static=True, default=False)  # some limit is enforced (one program serves any of them)
    wrist: str = field(static=True, default="poly345")  # the wrist's law (4-5-6-7 with zero boundary jerk)
    objective: str = field(static=True, default="paper")  # the accounting a search minimises (model.drive)
    clearance: bool = field(static=True, default=False)  # the search keeps the cell's clearance (then constrained)

    @property
    def dim(self) -> int:
        """Length of a decision vector: 3 (2 M_b + 1 − C)."""
        return 3 * self.family.dim_per_joint

    @property
    def free_dim(self) -> int:
        """The decision values in use, 3 (2 M + 1 − C) (host-side): ``dim`` less the
        bucket's padding. What a portfolio chooses its members by, so that an order in a
        bucket runs the search it runs alone."""
        return 3 * n_free(self.order, self.family.zero_jerk)

    @property
    def limits(self) -> tuple[str, ...]:
        """The limits the search enforces (those with a finite bound; host-side)."""
        return self.bounds.active()

    @property
    def order(self) -> int:
        return int(self.family.order)


def make_problem(
    robot: Robot,
    task: Task,
    M: int,
    *,
    bucket: int | None = None,
    samples: int | None = None,
    synthesis: str = "auto",
    scale_power: float = 2.0,
    limits: LimitsSpec = NO_LIMITS,
    energy: EnergySpec = PAPER,
    boundary: tuple[jax.Array, jax.Array] | None = None,
    cell: Cell | None = None,
) -> Problem:
    """Build the :class:`Problem` for order M of a task.

    Args:
      bucket: pad to this order (≥ M) so several M share one compiled program.
      samples: midpoint cells; default :func:`jaxpallet.motion.fourier.samples_for_order` of the bucket.
      synthesis: ``"matmul"``, ``"fft"`` or ``"auto"`` (by the bucket's order).
      limits: which limits the search enforces (default none), and the family's boundary
        jerk (``boundary_jerk: zero`` adds two constraints per joint).
      energy: the accounting the search minimises (:mod:`jaxpallet.model.drive`; default
        the paper's) and the regenerative supply's efficiency.
      boundary: the task's joint angles (4,) at S0 and Sf, if known (None: by inverse
        kinematics, :func:`~jaxpallet.model.task.joint_boundary`).
      cell: the obstacles to clear and the box the tool carries (None: none); with
        ``cell.enforce`` the search keeps its clearance (and is then constrained).
    """
    q0, qf = joint_boundary(robot, task) if boundary is None else boundary
    family = make_family(M, float(task.duration), bucket=bucket, scale_power=scale_power, zero_jerk=limits.zero_jerk)
    method = resolve_synthesis(synthesis, family.bucket)
    n = int(samples) if samples else samples_for_order(family.bucket)
    grid = TimeGrid.midpoint(task.duration, n)
    enforced = limit_bounds(robot, limits, q0, qf, float(task.duration), enforced=True)
    return Problem(
        robot=robot,
        family=family,
        basis=synthesis_basis(family, grid, method),
        grid=grid,
        q0=q0,
        qf=qf,
        payload=task.payload,
        bounds=enforced.scaled(1.0 - limits.margin),
        slack=jnp.asarray(limits.grid_slack),
        efficiency=jnp.asarray(energy.efficiency),
        cell=None if cell is None else cell.arrays(),
        synthesis=method,
        constrained=bool(enforced.active()) or (cell is not None and cell.enforce),
        wrist=limits.wrist_law,
        objective=energy.minimised,
        clearance=cell is not None and cell.enforce,
    )


def resampled(problem: Problem, samples: int) -> Problem:
    """The same problem on a midpoint grid of ``samples`` cells (a search may run on a
    coarser grid than the one its answer is reported on)."""
    if samples == problem.grid.size:
        return problem
    grid = TimeGrid.midpoint(problem.family.duration, samples)
    return problem.replace(grid=grid, basis=synthesis_basis(problem.family, grid, problem.synthesis))


def for_one(problem: Problem) -> Problem:
    """The problem as one trajectory's refinement computes with it fastest: the FFT
    synthesis above :data:`~jaxpallet.motion.synthesis.ONE_TRAJECTORY_FFT_ABOVE_M` on a
    midpoint grid (the matrix product's basis, read twice an evaluation for one vector,
    costs more there), the problem itself otherwise. The same values in float64 (the two
    syntheses agree to ~1e-13 relative). Several trajectories at once (a population, a
    batched refinement) keep the problem's synthesis: one product serves them all."""
    n = problem.grid.size
    if problem.synthesis != "matmul" or problem.family.bucket <= ONE_TRAJECTORY_FFT_ABOVE_M or n <= problem.family.bucket:
        return problem
    if not np.allclose(np.asarray(problem.grid.t), np.asarray(TimeGrid.midpoint(problem.family.duration, n).t), rtol=0.0, atol=1e-12):
        return problem  # the FFT synthesis needs the midpoint grid
    return problem.replace(synthesis="fft", basis=EMPTY_BASIS)


def retarget(
    problem: Problem,
    robot: Robot,
    task: Task,
    limits: LimitsSpec,
    boundary: tuple[jax.Array, jax.Array] | None = None,
    cell: Cell | None = None,
) -> Problem:
    """The same problem (family, grid, settings: the same compiled programs) for another
    task of the same duration: its joint angles at S0 and Sf (``boundary``; None: by
    inverse kinematics), payload and bounds, and (a problem with a cell) the ``cell`` it
    must clear (of the same capacity)."""
    q0, qf = joint_boundary(robot, task) if boundary is None else boundary
    enforced = limit_bounds(robot, limits, q0, qf, float(task.duration), enforced=True)
    out = problem.replace(q0=q0, qf=qf, payload=jnp.asarray(task.payload, dtype=float), bounds=enforced.scaled(1.0 - limits.margin))
    if problem.cell is not None and cell is not None:
        out = out.replace(cell=cell.arrays(problem.cell.boxes.shape[0]))
    return out


def at_order(problem: Problem, M: int) -> Problem:
    """The same task at another order M (in a bucket of its own), on the same grid."""
    old = problem.family
    family = make_family(M, float(old.duration), scale_power=old.scale_power, zero_jerk=old.zero_jerk)
    method = resolve_synthesis("auto", M)
    return problem.replace(family=family, basis=synthesis_basis(family, problem.grid, method), synthesis=method)


def carried(source: Problem, z: jax.Array, target: Problem) -> jax.Array:
    """A decision vector of ``source`` as one of ``target`` (the same task at another
    order): exactly the same motion when the target's order is the higher, its projection
    on the target's family otherwise."""
    return embed(source.family, target.family, _joint_z(source, jnp.asarray(z)), target.q0[:3], target.qf[:3]).reshape(-1)


def _joint_z(problem: Problem, z: jax.Array) -> jax.Array:
    return z.reshape(3, problem.family.dim_per_joint)


def coefficients(problem: Problem, z: jax.Array) -> jax.Array:
    """Physical Fourier coefficients (3, 2 M_b + 1) of joints 1-3 for a decision vector."""
    return family_coefficients(problem.family, _joint_z(problem, z), problem.q0[:3], problem.qf[:3])


@jax.jit
def motion(problem: Problem, z: jax.Array) -> Motion:
    """q, q̇, q̈, jerk of all four joints on the problem's grid, each (N, 4)."""
    c = coefficients(problem, z)
    joints = synthesize(problem.family, problem.basis, c, problem.grid.size, problem.synthesis)
    return with_wrist(joints, problem.q0, problem.qf, problem.family.duration, problem.grid.t, problem.wrist)


def boundary_error(problem: Problem, z: jax.Array) -> float:
    """The largest violation of the six rest-to-rest constraints of a decision vector."""
    return float(family_boundary_error(problem.family, jnp.asarray(z).reshape(3, -1), problem.q0[:3], problem.qf[:3]))
