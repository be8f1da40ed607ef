"""What a search computes over a :class:`~jaxpallet.search.problem.Problem`: the
jit-compiled, vmap-batched energy of Fourier trajectories (eq 54), the limits and the fitness.

One name per quantity, each jitted:

- :func:`trajectory_energy`: the :class:`~jaxpallet.model.energy.Energy` (per joint) of one
  decision vector; :func:`total_energy`: its total W_S, J; :func:`objective`: what a search
  minimises (W_S, or a drive-level accounting);
- :func:`constraint_values`: the enforced limits, sample by sample (for the refinement's
  augmented Lagrangian), and :func:`violation`, the worst excess over any enforced bound;
- :func:`fitness`: what a search ranks by: the objective, or, under limits, a
  feasibility-first value (feasible motions by energy, then infeasible ones by violation);
- :func:`population_fitness`: the fitness of a population, mapped with ``jax.vmap`` (in
  cache-sized chunks by default, optionally sharded over devices:
  :class:`~jaxpallet.search.layout.PopulationLayout`), with a validity flag.

Every one of them is one pass of the model over the grid (:func:`_samples`, a
:class:`Samples` of named per-sample series) and one reduction over the samples.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
from jax.sharding import NamedSharding, PartitionSpec

from jaxpallet.errors import ConfigError
from jaxpallet.model.drive import DriveEnergy, drive_energy, objective_power
from jaxpallet.model.dynamics import torque_terms
from jaxpallet.model.energy import Energy, Power, energy_from_power, power_terms
from jaxpallet.model.friction import moving_joints
from jaxpallet.model.geometry import CLEARANCE_UNIT, clearances, nearest_clearance, range_excess
from jaxpallet.model.joints import stack_joints
from jaxpallet.model.kinematics import arm_plane_points
from jaxpallet.model.limits import sample_ratios
from jaxpallet.motion.grid import sum_and_peak
from jaxpallet.motion.polynomial import polynomial
from jaxpallet.motion.synthesis import synthesize_series
from jaxpallet.search.layout import DEFAULT_LAYOUT, PopulationLayout
from jaxpallet.search.problem import Problem, Smoothing, coefficients


def _widths(smoothing: Smoothing | None) -> tuple[jax.Array | None, jax.Array | None]:
    return (None, None) if smoothing is None else (smoothing.sign_width, smoothing.abs_width)


class Samples(NamedTuple):
    """The model over the grid, sample by sample (each a Joints of (N,) arrays): the
    torques' terms (``torque_terms``: total, friction, ...), the powers (``power_terms``),
    q, q̇, and the jerk (None unless asked for)."""

    torques: dict
    powers: dict
    q: tuple
    qd: tuple
    jerk: tuple | None


def _samples(problem: Problem, z: jax.Array, smoothing: Smoothing | None, derivatives: int = 3) -> Samples:
    """One fused pass of the model over the grid: the :class:`Samples` of the trajectory a
    decision vector encodes (jerk only when ``derivatives`` is 4).

    The synthesis (:func:`~jaxpallet.motion.synthesis.synthesize_series`) gives one (N,)
    array per joint and derivative; everything after it is elementwise over the samples,
    one scalar per joint (:mod:`jaxpallet.model.joints`), so XLA fuses it with the
    integrals that follow into a few loops.
    """
    c = coefficients(problem, z)
    q, qd, qdd, *rest = synthesize_series(problem.family, problem.basis, c, problem.grid.size, problem.synthesis, derivatives)
    sw, aw = _widths(smoothing)
    moving = moving_joints(jnp.stack(qd), axis=-1)

    def sample(a, b, c):
        tau = torque_terms(problem.robot, a, b, c, payload=problem.payload, sign_width=sw, moving=moving)
        return tau, power_terms(problem.robot, tau["total"], tau["friction"], b, aw)

    tau, p = jax.vmap(sample)(q, qd, qdd)
    return Samples(tau, p, q, qd, rest[0] if rest else None)


def _power(problem: Problem, z: jax.Array, smoothing: Smoothing | None) -> Power:
    """The power series (N, 3) of the trajectory a decision vector encodes."""
    p = _samples(problem, z, smoothing).powers
    return Power(**{k: stack_joints(v) for k, v in p.items()})


@jax.jit
def trajectory_energy(problem: Problem, z: jax.Array, smoothing: Smoothing | None = None) -> Energy:
    """The :class:`Energy` (fields (3,), J) of the trajectory a decision vector encodes."""
    return energy_from_power(problem.grid, _power(problem, z, smoothing))


@jax.jit
def total_energy(problem: Problem, z: jax.Array, smoothing: Smoothing | None = None) -> jax.Array:
    """W_S, the total energy of joints 1-3 (eq 54), J."""
    return _objective_value(problem, z, smoothing, "paper")


@jax.jit
def trajectory_drive(problem: Problem, z: jax.Array, smoothing: Smoothing | None = None) -> DriveEnergy:
    """The drive-level accountings of a decision vector (:mod:`jaxpallet.model.drive`), J."""
    _, aw = _widths(smoothing)
    return drive_energy(problem.grid, _power(problem, z, smoothing), problem.efficiency, aw)


def _integral(problem: Problem, p: dict, smoothing: Smoothing | None, accounting: str) -> jax.Array:
    """The energy of ``accounting`` from the per-sample powers of :func:`_samples`, J."""
    return problem.grid.integrate(objective_power(accounting, p, problem.efficiency, _widths(smoothing)[1]))


RANGE_PENALTY = 1e3
"""The weight of the joints' ranges in an unconstrained search's objective: the energy (in
units of its start's) plus this times the mean square excess (rad²) of θ1, θ2, θ3 and
θ3 − θ2 past their ranges. Exactly 0 while the motion stays inside them, as the paper's
motions do; a constrained search enforces them by its augmented Lagrangian instead."""


def _range_rows(problem: Problem, q) -> tuple[jax.Array, ...]:
    """How far θ1, θ2, θ3 and θ3 − θ2 are past their ranges at each sample, rad (negative:
    inside). θ4 follows a polynomial law between its ends, which are checked: it is never
    past its range between them."""
    return range_excess(problem.robot.ranges, (*q, q[0]))[:4]


def _range_excess_square(problem: Problem, q) -> jax.Array:
    """Σ over θ1, θ2, θ3, θ3 − θ2 of the square excess past the ranges at each sample, rad²."""
    return sum(jnp.square(jnp.maximum(r, 0.0)) for r in _range_rows(problem, q))


def _objective_value(problem: Problem, z: jax.Array, smoothing: Smoothing | None, accounting: str) -> jax.Array:
    # under limits with the jerk row too, so that XLA computes the synthesis and the model
    # once for the objective and the constraints of an augmented Lagrangian (the same ops)
    p = _samples(problem, z, smoothing, derivatives=4 if problem.constrained else 3).powers
    return _integral(problem, p, smoothing, accounting)


def penalised_objective(problem: Problem, z: jax.Array, smoothing: Smoothing | None = None) -> tuple[jax.Array, jax.Array]:
    """An unconstrained search's objective: (the energy, J; the joints' range penalty,
    :data:`RANGE_PENALTY` times the mean square excess past the ranges, 0 inside them),
    from one pass of the model and one reduction over the samples."""
    s = _samples(problem, z, smoothing)
    p, q = s.powers, s.q
    power = objective_power(problem.objective, p, problem.efficiency, _widths(smoothing)[1])
    # one reduction over the samples for both (each reduction of its own would have XLA
    # write the model's values to memory for it: see search/programs.py)
    penalty = _range_excess_square(problem, q) * (RANGE_PENALTY / problem.grid.size)
    (value, penalty), _ = sum_and_peak((problem.grid.weights * power, penalty))
    return value, penalty


@jax.jit
def objective(problem: Problem, z: jax.Array, smoothing: Smoothing | None = None) -> jax.Array:
    """The energy a search minimises, J: the total energy W_S (the paper's accounting), or
    the problem's drive-level accounting (``problem.objective``)."""
    return _objective_value(problem, z, smoothing, problem.objective)


INFEASIBLE = 1e9
"""J: the floor of the fitness of a motion that breaks an enforced limit (feasible motions
cost ~1e3 J here), so that every feasible motion ranks before every infeasible one."""


def tool_path(problem: Problem, q) -> tuple[tuple[jax.Array, jax.Array, jax.Array], jax.Array]:
    """The tool point (X, Y, Z) and its yaw Φ = θ1 + θ4 at each sample of the grid, from
    joints 1-3 (N,) each; the wrist follows its polynomial law."""
    r, z = arm_plane_points(problem.robot, q[1], q[2])["tool"]
    wrist = polynomial(problem.wrist, problem.q0[3:], problem.qf[3:], problem.family.duration, problem.grid.t).q[:, 0]
    return (r * jnp.cos(q[0]), r * jnp.sin(q[0]), z), q[0] + wrist


CLEARANCE_STRIDE = 3
"""A search checks the clearance at every third sample of its grid (the motion is smooth
at that scale; the dense check of every answer sees between them, and a clearance it finds
broken raises the margin and refines again): a third of the cost of the cell's constraints."""


def _cell_rows(problem: Problem, q) -> jax.Array:
    """The cell's constraints as g <= 0, one flat vector: the ranges' excess of θ1, θ2,
    θ3, θ3 − θ2 at each sample (rad), and with a cell to clear (margin − clearance) /
    :data:`~jaxpallet.model.geometry.CLEARANCE_UNIT` at every :data:`CLEARANCE_STRIDE`-th
    sample."""
    rows = [r.reshape(-1) for r in _range_rows(problem, q)]
    if problem.clearance:
        rows.append(_clearance_row(problem, q))
    return jnp.concatenate(rows)


def _clearance_row(problem: Problem, q, gradient: bool = True) -> jax.Array:
    """(margin − clearance) / :data:`~jaxpallet.model.geometry.CLEARANCE_UNIT` at every
    :data:`CLEARANCE_STRIDE`-th sample (the problem has a cell to clear). ``gradient``: the
    clearance as :func:`~jaxpallet.model.geometry.nearest_clearance` takes it (its gradient
    the nearest obstacle's alone: the refinement's); else the least of
    :func:`~jaxpallet.model.geometry.clearances` (the same values, no second look at the
    nearest: for values alone)."""
    (x, y, z), yaw = tool_path(problem, q)
    cell, k = problem.cell, CLEARANCE_STRIDE
    least = nearest_clearance if gradient else lambda cell, tool, yaw: jnp.min(clearances(cell, tool, yaw))
    nearest = jax.vmap(lambda a, b, c, d: least(cell, (a, b, c), d))(x[::k], y[::k], z[::k], yaw[::k])
    return (cell.margin - nearest) * (1.0 / CLEARANCE_UNIT)


def _limit_terms(problem: Problem, z: jax.Array, smoothing: Smoothing | None):
    """The objective (J), the peak-limit ratios per sample (each a Joints of (N,) arrays, in
    the order of :data:`jaxpallet.model.limits.PEAK_LIMITS`), the RMS-torque ratios (Joints
    of scalars) and the cell's constraints (:func:`_cell_rows`) of a decision vector, from
    one pass of the dynamics."""
    tau, p, q, qd, jerk = _samples(problem, z, smoothing, derivatives=4)  # (Samples, unpacked by name order)
    robot, bounds, grid = problem.robot, problem.bounds, problem.grid
    value = _integral(problem, p, smoothing, problem.objective)
    ratios = sample_ratios(robot, bounds, qd, tau["total"], jerk)
    n = robot.drive.gear_ratio
    mean_square = (grid.integrate(jnp.square(t * (1.0 / n[j]))) / problem.family.duration for j, t in enumerate(tau["total"]))
    rms = tuple(jnp.sqrt(m) / bounds.rms_torque[j] for j, m in enumerate(mean_square))
    return value, ratios, rms, _cell_rows(problem, q)


def _value_and_violation(problem: Problem, z: jax.Array) -> tuple[jax.Array, jax.Array]:
    """The objective (J) and :func:`violation` of a decision vector, exact model, from one
    pass of the model and one reduction over the samples (:func:`~jaxpallet.motion.grid.sum_and_peak`):
    the integrals (energy, the mean squares of the motor torques) and the worst per-sample
    excess (peak limits and ranges) together; the clearance, on its own sparser grid, apart."""
    tau, p, q, qd, jerk = _samples(problem, z, None, derivatives=4)
    robot, bounds, grid = problem.robot, problem.bounds, problem.grid
    n = robot.drive.gear_ratio
    w = grid.weights
    power = objective_power(problem.objective, p, problem.efficiency)
    squares = tuple(w * jnp.square(t * (1.0 / n[j])) for j, t in enumerate(tau["total"]))
    ratios = sample_ratios(robot, bounds, qd, tau["total"], jerk)
    excess = functools.reduce(jnp.maximum, (*(r - 1.0 for limit in ratios for r in limit), *_range_rows(problem, q)))
    (value, *mean_square), worst = sum_and_peak((w * power, *squares), excess)
    rms = (jnp.sqrt(m / problem.family.duration) / bounds.rms_torque[j] - 1.0 for j, m in enumerate(mean_square))
    worst = functools.reduce(jnp.maximum, rms, worst)
    if problem.clearance:
        worst = jnp.maximum(worst, jnp.max(_clearance_row(problem, q, gradient=False)))
    return value, jnp.maximum(worst, 0.0)


def limit_terms(problem: Problem, z: jax.Array, smoothing: Smoothing | None = None) -> tuple[jax.Array, ...]:
    """The objective (J) and the enforced limits as g <= 0, from one pass of the model:
    (4, 3, N), ratio − 1 of each peak limit (:data:`jaxpallet.model.limits.PEAK_LIMITS`)
    per joint and sample (−1 where not enforced), (3,) for the RMS torque, and (R,) the
    cell's (:func:`_cell_rows`: the joints' ranges, and the clearance with a cell). With
    ``smoothing``, from the smoothed model (the refinement's; widths of 0 are the exact
    model). Samples are the minor axis (each limit's row is contiguous)."""
    value, ratios, rms, cell_rows = _limit_terms(problem, z, smoothing)
    return value, jnp.stack([jnp.stack(r) for r in ratios]) - 1.0, jnp.stack(rms) - 1.0, cell_rows


@jax.jit
def constraint_values(problem: Problem, z: jax.Array, smoothing: Smoothing | None = None) -> tuple[jax.Array, ...]:
    """The enforced limits as g <= 0 (:func:`limit_terms` without the objective)."""
    return limit_terms(problem, z, smoothing)[1:]


@jax.jit
def violation(problem: Problem, z: jax.Array) -> jax.Array:
    """The worst excess over an enforced bound on the grid (0 when every limit holds), exact model."""
    return _value_and_violation(problem, z)[1]


def safe_fitness(value: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(fitness, valid): NaN or ±inf become +inf, flagged invalid."""
    valid = jnp.isfinite(value)
    return jnp.where(valid, value, jnp.inf), valid


@jax.jit
def fitness(problem: Problem, z: jax.Array) -> jax.Array:
    """What a search minimises, exact model: the :func:`objective` (J) when no limit is
    enforced; under limits, the objective of a motion within them (violation <=
    ``problem.slack``), else :data:`INFEASIBLE` x (1 + violation)."""
    if not problem.constrained:
        value, penalty = penalised_objective(problem, z)
        return value * (1.0 + penalty)
    value, v = _value_and_violation(problem, z)
    return jnp.where(v <= problem.slack, value, INFEASIBLE * (1.0 + v))


@jax.jit
def start_score(problem: Problem, z: jax.Array) -> jax.Array:
    """How a warm start is ranked before a refinement (J): the objective times (1 + its
    worst violation), with no cliff at the limits. A refinement leaves a start that breaks
    a limit by a little (an answer without the cell that grazes the stack) at about its
    energy, so such a start must not rank behind every start within the limits, as it does
    by :func:`fitness`."""
    if not problem.constrained:
        return fitness(problem, z)
    value, v = _value_and_violation(problem, z)
    return value * (1.0 + jnp.maximum(v, 0.0))


@jax.jit
def fitness_and_energy(problem: Problem, z: jax.Array) -> tuple[jax.Array, jax.Array]:
    """:func:`fitness` and :func:`total_energy` of a decision vector, from one program."""
    return fitness(problem, z), total_energy(problem, z)


@functools.partial(jax.jit, static_argnames="layout")
def population_fitness(problem: Problem, population: jax.Array, layout: PopulationLayout = DEFAULT_LAYOUT) -> tuple[jax.Array, jax.Array]:
    """:func:`fitness` of every individual: population (P, dim) → (fitness (P,), valid (P,)),
    float64, computed in ``layout.precision`` (float32 by default: a search ranks
    with it; :class:`~jaxpallet.search.layout.PopulationLayout`).

    The problem is one instance (as a physics model is); how a population is spread is
    the ``layout``'s: the population is sharded over the devices of its mesh
    (population size a multiple of the device count) and evaluated in chunks. Compiles once
    per shape; inside a compiled search it is traced in place.
    """
    if layout.precision == "float32":  # the whole problem and the population in float32; fitness back in float64
        problem, population = as_float32(problem), population.astype(jnp.float32)
    one = lambda z: fitness(problem, z)
    sharding = None
    if layout.mesh is not None:
        n = layout.mesh.devices.size
        if population.shape[0] % n:
            raise ConfigError(f"a population of {population.shape[0]} cannot be split evenly over {n} devices")
        sharding = NamedSharding(layout.mesh, PartitionSpec("population"))
        population = jax.lax.with_sharding_constraint(population, sharding)
    chunk = layout.chunk_for(population.shape[0], problem.grid.size)
    if chunk is not None:
        values = jax.lax.map(one, population, batch_size=chunk)
    else:
        values = jax.vmap(one)(population)
    if sharding is not None:
        values = jax.lax.with_sharding_constraint(values, sharding)
    return safe_fitness(values.astype(jnp.float64))


def for_population(problem: Problem, layout: PopulationLayout = DEFAULT_LAYOUT) -> Problem:
    """The problem as :func:`population_fitness` computes with it: in the layout's precision.
    A compiled search takes it so, cast once outside the program (the fitness would
    otherwise cast the whole problem, the synthesis's basis table included, at every call)."""
    return as_float32(problem) if layout.precision == "float32" else problem


def as_float32(problem: Problem) -> Problem:
    """The problem with every floating-point leaf in float32 (a population's fitness in
    ``layout.precision = "float32"``)."""
    cast = lambda x: x.astype(jnp.float32) if jnp.issubdtype(jnp.result_type(x), jnp.floating) else x
    return jax.tree_util.tree_map(cast, problem)
