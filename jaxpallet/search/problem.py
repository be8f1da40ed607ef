"""The search problem: the jit-compiled, vmap-batched energy of Fourier trajectories (eq 54).

A :class:`Problem` bundles everything one evaluation needs: the robot, the constrained
Fourier family, the time grid and its synthesis basis, and the boundary joint angles.
One name per quantity, each jitted:

- :func:`trajectory_energy`: the :class:`~jaxpallet.model.energy.Energy` (per joint) of one
  decision vector;
- :func:`total_energy`: its total W_S, the fitness;
- :func:`population_energy`: the totals of a population, mapped with ``jax.vmap`` (in
  cache-sized chunks by default, optionally sharded over devices:
  :class:`~jaxpallet.search.layout.PopulationLayout`), with a validity flag.

Shapes depend only on the family's bucket and the sample count, so a search compiles once
per (bucket, N), never per generation.

Decision vectors are flat, (3 · (2 M_b − 5),): joints 1-3, each its 2 M_b − 5 free values
(the wrist follows the 3-4-5 law and costs no energy in this model, §2.3).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from jax.sharding import NamedSharding, PartitionSpec

from jaxpallet._pytree import pytree_dataclass
from jaxpallet.errors import ConfigError
from jaxpallet.model.energy import Energy, energy_from_power, power
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task, joint_boundary
from jaxpallet.motion import fourier as F
from jaxpallet.motion import synthesis as S
from jaxpallet.motion.grid import TimeGrid
from jaxpallet.motion.polynomial import poly345
from jaxpallet.motion.sampled import Motion
from jaxpallet.search.layout import DEFAULT_LAYOUT, PopulationLayout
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
    family: F.FourierFamily
    basis: S.SynthesisBasis
    grid: TimeGrid
    q0: jax.Array  # (4,) joint angles at S0
    qf: jax.Array  # (4,) joint angles at Sf
    payload: jax.Array
    synthesis: str = field(static=True, default="matmul")
    layout: PopulationLayout = field(static=True, default=DEFAULT_LAYOUT)

    @property
    def dim(self) -> int:
        """Length of a decision vector: 3 (2 M_b − 5)."""
        return 3 * self.family.dim_per_joint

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
    layout: PopulationLayout = DEFAULT_LAYOUT,
) -> Problem:
    """Build the :class:`Problem` for order M of a task.

    Args:
      bucket: pad to this order (≥ M) so several M share one compiled program.
      samples: midpoint cells; default :func:`jaxpallet.fourier.samples_for_order` of the bucket.
      synthesis: ``"matmul"``, ``"fft"`` or ``"auto"`` (by the bucket's order).
      layout: sharding over devices and chunking of populations (:func:`make_layout`).
    """
    q0, qf = joint_boundary(robot, task)
    family = F.make_family(M, float(task.duration), bucket=bucket, scale_power=scale_power)
    method = S.resolve_synthesis(synthesis, family.bucket)
    n = int(samples) if samples else F.samples_for_order(family.bucket)
    grid = TimeGrid.midpoint(task.duration, n)
    return Problem(
        robot=robot,
        family=family,
        basis=S.synthesis_basis(family, grid, method),
        grid=grid,
        q0=q0,
        qf=qf,
        payload=task.payload,
        synthesis=method,
        layout=layout,
    )


def _joint_z(problem: Problem, z: jax.Array) -> jax.Array:
    return z.reshape(3, problem.family.dim_per_joint)


def coefficients(problem: Problem, z: jax.Array) -> jax.Array:
    """Physical Fourier coefficients (3, 2 M_b + 1) of joints 1-3 for a decision vector."""
    return F.coefficients(problem.family, _joint_z(problem, z), problem.q0[:3], problem.qf[:3])


@jax.jit
def motion(problem: Problem, z: jax.Array) -> Motion:
    """q, q̇, q̈, jerk of all four joints on the problem's grid, each (N, 4)."""
    c = coefficients(problem, z)
    joints = S.synthesize(problem.family, problem.basis, c, problem.grid.size, problem.synthesis)
    return S.with_wrist(joints, problem.q0, problem.qf, problem.family.duration, problem.grid.t)


@jax.jit
def trajectory_energy(problem: Problem, z: jax.Array, smoothing: Smoothing | None = None) -> Energy:
    """The :class:`Energy` (fields (3,), J) of the trajectory a decision vector encodes."""
    c = coefficients(problem, z)
    q, qd, qdd, _ = S.synthesize(problem.family, problem.basis, c, problem.grid.size, problem.synthesis)
    sw = None if smoothing is None else smoothing.sign_width
    aw = None if smoothing is None else smoothing.abs_width
    p = power(problem.robot, q, qd, qdd, payload=problem.payload, sign_width=sw, abs_width=aw)
    return energy_from_power(problem.grid, p)


@jax.jit
def total_energy(problem: Problem, z: jax.Array, smoothing: Smoothing | None = None) -> jax.Array:
    """W_S, the total energy of joints 1-3 (eq 54), J: the fitness to minimise."""
    return jnp.sum(trajectory_energy(problem, z, smoothing).total)


def safe_fitness(value: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(fitness, valid): NaN or ±inf become +inf, flagged invalid."""
    valid = jnp.isfinite(value)
    return jnp.where(valid, value, jnp.inf), valid


@jax.jit
def population_energy(problem: Problem, population: jax.Array) -> tuple[jax.Array, jax.Array]:
    """Total energy of every individual: population (P, dim) → (fitness (P,), valid (P,)).

    With ``problem.layout`` the population is sharded over the devices of its mesh
    (population size a multiple of the device count) and evaluated in chunks. Compiles once
    per shape; inside a compiled search it is traced in place.
    """
    one = lambda z: total_energy(problem, z)
    layout = problem.layout
    sharding = None
    if layout.mesh is not None:
        n = layout.mesh.devices.size
        if population.shape[0] % n:
            raise ConfigError(f"a population of {population.shape[0]} cannot be split evenly over {n} devices")
        sharding = NamedSharding(layout.mesh, PartitionSpec("population"))
        population = jax.lax.with_sharding_constraint(population, sharding)
    chunk = layout.chunk_for(population.shape[0], problem.grid.size)
    if chunk is not None:
        energies = jax.lax.map(one, population, batch_size=chunk)
    else:
        energies = jax.vmap(one)(population)
    if sharding is not None:
        energies = jax.lax.with_sharding_constraint(energies, sharding)
    return safe_fitness(energies)


@jax.jit
def fit_path(problem: Problem, target: Motion, weights: tuple[float, float, float] = (1.0, 0.0, 0.0)) -> jax.Array:
    """The decision vector whose motion best matches ``target`` on the grid, least squares.

    The motion is affine in z, so each joint is one linear least-squares problem over its
    q, q̇, q̈ misfits (weighted by ``weights``). Whatever the fit, the result meets the
    boundary constraints exactly.

    Args:
      target: the path to encode, sampled on the problem's grid, fields (N, ≥ 3).

    Returns:
      the flat decision vector (3 (2 M_b − 5),).
    """
    fam, K = problem.family, problem.family.dim_per_joint
    w = jnp.asarray(weights)[:, None]

    def channels(zj, j):  # (3, N): q, q̇, q̈ of joint j
        c = F.coefficients(fam, zj[None], problem.q0[j : j + 1], problem.qf[j : j + 1])
        q, qd, qdd, _ = S.synthesize(fam, problem.basis, c, problem.grid.size, problem.synthesis)
        return w * jnp.stack([q[:, 0], qd[:, 0], qdd[:, 0]])

    out = []
    for j in range(3):
        zero = jnp.zeros(K)
        A = jax.jacfwd(channels)(zero, j).reshape(-1, K)
        b = (w * jnp.stack([target.q[:, j], target.qd[:, j], target.qdd[:, j]]) - channels(zero, j)).reshape(-1)
        sol, *_ = jnp.linalg.lstsq(A, b)
        out.append(sol * fam.free_mask)
    return jnp.stack(out).reshape(-1)


def poly345_start(robot: Robot, task: Task, problem: Problem, fit_order: int = 16) -> jax.Array:
    """The 3-4-5 path as a decision vector of ``problem``: its least-squares fit at order
    min(M, ``fit_order``), embedded exactly into M.

    The 3-4-5 path is all but inside the family already at M = 8 (its energy to 1e-9), so
    fitting at a low order and embedding loses nothing and costs O(M) instead of O(M²N).
    """
    M = min(problem.order, fit_order)
    small = problem if M == problem.order else make_problem(robot, task, M)
    z = fit_path(small, poly345(small.q0, small.qf, small.family.duration, small.grid.t))
    if small is problem:
        return z
    return F.embed(small.family, problem.family, _joint_z(small, z), problem.q0[:3], problem.qf[:3]).reshape(-1)


def boundary_error(problem: Problem, z: jax.Array) -> float:
    """The largest violation of the six rest-to-rest constraints of a decision vector."""
    return float(S.boundary_error(problem.family, jnp.asarray(z).reshape(3, -1), problem.q0[:3], problem.qf[:3]))
