"""Planning a whole pallet: every transfer optimised, every segment's energy, and
(optionally) durations re-timed for energy.

A pallet's cycles (:mod:`jaxpallet.model.pallet`) are independent, and neighbouring
transfers differ by a case width, so each transfer starts from the nearest one planned
before (or from an atlas), with the full search as the fallback
(:mod:`jaxpallet.cell.transfers`); each is saved as it is planned (a rerun into the same
folder plans only what is missing). Beside each optimum stand the 3-4-5 and 4-5-6-7
laws of the same move, and the four vertical segments of its cycle (straight lines,
:mod:`jaxpallet.model.cycle`), so the pallet's energy is reported in full, per accounting
of :mod:`jaxpallet.model.drive` (:func:`jaxpallet.report.pallet.totals` adds them up).

Re-timing (``pallet.retime: energy_per_cycle_time``): each transfer i is optimised at a
few candidate durations T_ik (``RETIME_FACTORS`` × T); for a multiplier λ >= 0 each picks
the k that minimises E_ik + λ T_ik (infeasible candidates excluded), and λ is bisected to
the smallest value whose total time Σ_i T_i fits the budget (the same total transfer time
as without re-timing, or ``pallet.transfer_time``). This is the Lagrangian relaxation of
min Σ E_i(T_i) s.t. Σ T_i <= budget; on the candidate grid it is exact wherever the
energies are convex in T (the usual case: a slower move costs less, ever less so).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import jax.numpy as jnp
import numpy as np

from jaxpallet.cell.detour import clear_polynomial, law_record
from jaxpallet.cell.serve import cores
from jaxpallet.cell.transfers import DEFAULT_PLANNING, Hint, PlannedMoves, PlanningSpec, better_record, plan_transfers
from jaxpallet.errors import ConfigError
from jaxpallet.io.stores import RunStore
from jaxpallet.model.cycle import line_drive
from jaxpallet.model.geometry import CellSpec
from jaxpallet.model.pallet import PalletSpec, Placement, Transfer, approach, transfers
from jaxpallet.model.robot import Robot
from jaxpallet.plan.runs import RunPlan
from jaxpallet.records import DriveEnergy, RunRecord

RETIME_FACTORS = (0.8, 0.9, 1.0, 1.15, 1.3)
"""Candidate durations of a re-timed transfer, as multiples of ``cycle.transfer``."""


@dataclasses.dataclass(frozen=True)
class Segment:
    """One vertical segment of a cycle: its energy in every accounting (a
    :class:`~jaxpallet.records.DriveEnergy`), its largest distance from the vertical line
    through its ends (m), payload (kg) and duration (s)."""

    energy: DriveEnergy
    off_vertical_m: float
    payload: float
    duration: float


@dataclasses.dataclass(frozen=True)
class Move:
    """One planned transfer: the transfer, its optimum's record and those of the 3-4-5 and
    4-5-6-7 laws of the same move; with a cell, each law's collision-free version where the
    law itself does not clear the cell (its path lifted at the middle until it does: a
    detour, :func:`~jaxpallet.cell.detour.clear_polynomial`; None: the law clears it, or none was found), and the
    optimum of the same move planned without the cell (the price of clearance)."""

    transfer: Transfer
    optimum: RunRecord
    poly345: RunRecord
    poly4567: RunRecord
    poly345_clear: RunRecord | None = None
    poly4567_clear: RunRecord | None = None
    free: RunRecord | None = None
    z: np.ndarray | None = None  # the optimum's decision vector (for figures)

    def clear_baseline(self, law: str) -> RunRecord:
        """A polynomial law that clears the cell: the law, or its detour."""
        plain, detour = (self.poly345, self.poly345_clear) if law == "poly345" else (self.poly4567, self.poly4567_clear)
        return detour if detour is not None else plain

    @property
    def peak_jerk_ratio(self) -> float:
        """The optimum's largest peak jerk over the 3-4-5 law's, over the joints."""
        return float(np.max(np.asarray(self.optimum.jerk.peak) / np.maximum(np.asarray(self.poly345.jerk.peak), 1e-12)))


@dataclasses.dataclass(frozen=True)
class Retiming:
    """What re-timing chose: the candidate factors, the time budget (s), the multiplier λ
    (J/s) and the total transfer time of the choice (s)."""

    factors: tuple[float, ...]
    budget_s: float
    multiplier_J_per_s: float
    total_transfer_s: float
    method: str = "Lagrangian relaxation over candidate durations, bisection on the multiplier"


@dataclasses.dataclass(frozen=True)
class PalletPlan:
    """A planned pallet: every move, the vertical segments of each case (``L01-C02`` →
    segment name → :class:`Segment`), the cases skipped as out of reach, the seconds spent
    planning, and the re-timing (None: every transfer at ``cycle.transfer``)."""

    moves: list[Move]
    segments: dict[str, dict[str, Segment]]
    skipped: list[str]
    planning_s: float
    retime: Retiming | None = None


def segment(robot: Robot, p0, p1, duration: float, payload: float, law: str, efficiency: float) -> Segment:
    """One vertical segment's :class:`Segment`."""
    drive, off = line_drive(robot, p0, p1, duration, payload, efficiency, law=law)
    return Segment(drive, off, float(payload), float(duration))


def pick_segments(robot: Robot, spec: PalletSpec, efficiency: float) -> dict[str, Segment]:
    """The two vertical segments at the pick point (lift loaded, lower empty): the same for
    every case of a pattern."""
    c, mass = spec.cycle, spec.case_mass
    pick = np.asarray(spec.pick, dtype=float)
    up_pick = approach(pick, c.approach)
    return {
        "lift at pick": segment(robot, pick, up_pick, c.lift, mass, c.vertical_law, efficiency),
        "lower at pick": segment(robot, up_pick, pick, c.lower, 0.0, c.vertical_law, efficiency),
    }


def vertical_segments(
    robot: Robot, spec: PalletSpec, place: Placement, efficiency: float, at_pick: dict[str, Segment] | None = None
) -> dict[str, Segment]:
    """The four vertical segments of a case's cycle (lift and lower, loaded and empty);
    ``at_pick``: the pattern's :func:`pick_segments` (None: computed here)."""
    c, mass = spec.cycle, spec.case_mass
    at_pick = pick_segments(robot, spec, efficiency) if at_pick is None else at_pick
    up_place = approach(place.pose, c.approach)
    return {
        "lift at pick": at_pick["lift at pick"],
        "lower at place": segment(robot, up_place, place.pose, c.lower, mass, c.vertical_law, efficiency),
        "lift at place": segment(robot, place.pose, up_place, c.lift, 0.0, c.vertical_law, efficiency),
        "lower at pick": at_pick["lower at pick"],
    }


def _with_duration(transfer: Transfer, T: float) -> Transfer:
    return dataclasses.replace(transfer, task=transfer.task.replace(duration=jnp.asarray(float(T))))


def retime(candidates: dict[str, list[tuple[float, float, bool]]], budget: float) -> tuple[dict[str, int], float]:
    """Pick per move one candidate (T, E, feasible) minimising Σ E under Σ T <= budget, by
    the Lagrangian relaxation described in the module docstring. Returns (move → index
    of its pick, λ in J/s).

    Raises:
      ConfigError: even the shortest feasible candidates exceed the budget.
    """

    def choose(lam: float) -> tuple[dict[str, int], float]:
        pick, total = {}, 0.0
        for key, cands in candidates.items():
            costs = [E + lam * T if ok else np.inf for T, E, ok in cands]
            k = int(np.argmin(costs))
            if not np.isfinite(costs[k]):
                raise ConfigError(f"pallet.retime: move {key} has no candidate duration within the limits")
            pick[key] = k
            total += cands[k][0]
        return pick, total

    pick, total = choose(0.0)
    if total <= budget:
        return pick, 0.0
    hi = 1.0
    while choose(hi)[1] > budget:
        hi *= 4.0
        if hi > 1e9:
            shortest = sum(min(T for T, _, ok in c if ok) for c in candidates.values())
            raise ConfigError(f"pallet.transfer_time = {budget:g} s is shorter than the shortest feasible plan ({shortest:.4g} s)")
    lo = 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if choose(mid)[1] > budget:
            lo = mid
        else:
            hi = mid
    return choose(hi)[0], hi


def retimed_transfers(
    plan: RunPlan, robot: Robot, spec: PalletSpec, moves: list[Transfer], records: dict[str, RunRecord], plan_at: Callable
) -> tuple[dict[str, Transfer], dict[str, RunRecord], Retiming, float]:
    """Re-time the pallet (see the module docstring): every move planned at each of
    :data:`RETIME_FACTORS` × T by ``plan_at(timed_moves, tag)`` (the factor 1 is
    ``records``), then one duration per move by :func:`retime`. Returns the chosen
    transfers and records by key, the :class:`Retiming` and the seconds spent planning."""
    budget = spec.transfer_time or len(moves) * spec.cycle.transfer
    candidates: dict[str, list[tuple[float, float, bool]]] = {m.key: [] for m in moves}
    options: dict[str, list[tuple[Transfer, RunRecord]]] = {m.key: [] for m in moves}
    seconds = 0.0
    for f in RETIME_FACTORS:
        timed = [_with_duration(m, f * spec.cycle.transfer) for m in moves]
        tag = f"@{f:g}T"
        if f == 1.0:
            found = {m.key + tag: records[m.key] for m in moves}
        else:
            done = plan_at(timed, tag)
            found, seconds = done.records, seconds + done.seconds
        for m, t in zip(moves, timed, strict=True):
            rec = found[m.key + tag]
            candidates[m.key].append((float(t.task.duration), rec.total, rec.feasible))
            options[m.key].append((t, rec))
    pick, lam = retime(candidates, budget)
    chosen = {k: options[k][i] for k, i in pick.items()}
    total = sum(float(t.task.duration) for t, _ in chosen.values())
    retiming = Retiming(factors=RETIME_FACTORS, budget_s=budget, multiplier_J_per_s=lam, total_transfer_s=total)
    return {k: t for k, (t, _) in chosen.items()}, {k: r for k, (_, r) in chosen.items()}, retiming, seconds


def plan_pallet(
    plan: RunPlan,
    robot: Robot,
    spec: PalletSpec,
    folder: Path,
    *,
    planning: PlanningSpec = DEFAULT_PLANNING,
    progress: Callable[[str], None] = lambda line: None,
    cell: CellSpec | None = None,
) -> PalletPlan:
    """Plan a pallet (see the module docstring): every move beside its polynomial laws,
    the segments of every case. Resumes from ``folder/moves/``.

    With a ``cell`` every transfer clears the stack as it stands when its case is placed,
    the board, the conveyor and the cell's boxes (:func:`~jaxpallet.model.pallet.transfers`);
    the polynomial laws are checked against the same obstacles and, where they collide,
    made collision-free by a detour; and (``planning.free_reference``) every move is also
    planned without the cell, for the price of clearance, first: a move's answer without
    the cell is its first warm start with the cell, and the energy the rule holds it to
    (the clearance only adds constraints, so that energy is a lower bound)."""
    moves, skipped = transfers(robot, spec, cell)
    for reason in skipped:
        progress(f"[pallet] skipped: {reason}")
    store = RunStore(Path(folder) / "moves")
    progress(f"[pallet] {spec.name}: {len(moves) // 2} cases, {len(moves)} transfers of T = {spec.cycle.transfer:g} s, M = {plan.M}")

    def plan_at(timed: list[Transfer], tag: str = "", hints=None, how: PlanningSpec = planning) -> PlannedMoves:
        return plan_transfers(plan, robot, timed, store, how, progress=progress, tag=tag, hints=hints)

    free: dict[str, RunRecord] = {}
    planning_s, hints = 0.0, None
    if cell is not None and planning.free_reference:  # first: each move's answer without the cell starts it with the cell
        found = plan_at([dataclasses.replace(m, cell=None) for m in moves], "@free", how=planning.free)
        free, planning_s = {m.key: found.records[m.key + "@free"] for m in moves}, found.seconds
        if planning.warm:
            hints = {k: Hint(found.z[k + "@free"], r.total, f"{k} without the cell") for k, r in free.items() if r.feasible}
    optima = plan_at(moves, hints=hints)
    records, planning_s = optima.records, planning_s + optima.seconds
    chosen, retiming = {m.key: m for m in moves}, None
    if spec.retime == "energy_per_cycle_time":
        chosen, records, retiming, seconds = retimed_transfers(plan, robot, spec, moves, records, plan_at)
        planning_s += seconds

    def baselines(m: Transfer) -> Move:  # the move's polynomial laws beside its optimum (and their detours)
        t = chosen[m.key]
        p345, p4567 = (law_record(plan, robot, t.task, t.cell, law) for law in ("poly345", "poly4567"))
        clear = [clear_polynomial(plan, robot, t.task, t.cell, law, r) for law, r in (("poly345", p345), ("poly4567", p4567))]
        z = None if retiming is not None else optima.z[m.key]
        return Move(t, records[m.key], p345, p4567, *clear, free=free.get(m.key), z=z)

    efficiency = float(plan.energy.efficiency)
    cases = {f"L{m.placement.layer:02d}-C{m.placement.case:02d}": m.placement for m in moves}
    with ThreadPoolExecutor(cores()) as pool:  # each is its own small program: the cores run two at once
        at_pick = pool.submit(pick_segments, robot, spec, efficiency)
        planned = pool.map(baselines, moves)
        done = pool.map(lambda place: vertical_segments(robot, spec, place, efficiency, at_pick.result()), cases.values())
        planned, segments = list(planned), dict(zip(cases, done, strict=True))
    return PalletPlan(moves=planned, segments=segments, skipped=skipped, planning_s=planning_s, retime=retiming)


def better_of(first: PalletPlan, improved: PalletPlan) -> tuple[PalletPlan, list[str]]:
    """A pallet's first answer and its improvement (the same pattern planned twice) made
    one: each move the better of its two optima (within the limits first, then the lower
    energy; a tie keeps the first answer), its answer without the cell the better of its
    two; the planning time both passes'. Returns the plan and the moves whose improvement
    stands (their keys)."""
    ahead = {m.transfer.key: m for m in improved.moves}
    if set(ahead) != {m.transfer.key for m in first.moves}:
        raise ValueError("better_of: the two plans hold other moves")
    moves, kept = [], []
    for m in first.moves:
        other = ahead[m.transfer.key]
        best = m if better_record(m.optimum, other.optimum) is m.optimum else other
        kept += [] if best is m else [m.transfer.key]
        moves.append(dataclasses.replace(best, free=better_record(m.free, other.free)))
    seconds = first.planning_s + improved.planning_s
    return dataclasses.replace(improved, moves=moves, planning_s=seconds), kept


__all__ = [
    "RETIME_FACTORS",
    "Move",
    "PalletPlan",
    "Retiming",
    "Segment",
    "better_of",
    "pick_segments",
    "plan_pallet",
    "retime",
    "vertical_segments",
]
