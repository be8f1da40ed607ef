"""Planning a whole pallet: every transfer optimised in batches, every segment's energy,
the totals per pallet and per case, and (optionally) durations re-timed for energy.

A pallet's cycles (:mod:`jaxpallet.model.pallet`) are independent, so their transfers are
planned together: chunks of ``chunk`` transfers, each one compiled program
(:func:`jaxpallet.plan.batch.plan_batch`), each saved as it finishes (a rerun into the
same folder plans only what is missing). Beside each optimum stand the 3-4-5 and 4-5-6-7
laws of the same move, and the four vertical segments of its cycle (straight lines,
:mod:`jaxpallet.model.cycle`), so the pallet's energy is reported in full, per accounting
of :mod:`jaxpallet.model.drive`.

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
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import jax.numpy as jnp
import numpy as np

from jaxpallet.errors import ConfigError
from jaxpallet.io.records import RunStore
from jaxpallet.model.cycle import line_energy
from jaxpallet.model.drive import ACCOUNTINGS
from jaxpallet.model.kinematics import forward_kinematics
from jaxpallet.model.pallet import PalletSpec, Placement, Transfer, approach, transfers
from jaxpallet.model.robot import Robot
from jaxpallet.plan.batch import plan_batch
from jaxpallet.plan.execute import drive_record, execute_polynomial
from jaxpallet.plan.runs import RunPlan, plan_fingerprint
from jaxpallet.search.layout import DEFAULT_LAYOUT, PopulationLayout

RETIME_FACTORS = (0.8, 0.9, 1.0, 1.15, 1.3)
"""Candidate durations of a re-timed transfer, as multiples of ``cycle.transfer``."""


def _energies(record: dict[str, Any]) -> dict[str, float]:
    """A run record's energy in every accounting, J."""
    drive = record["drive"]
    return {"paper": float(record["energy"]["sum"]["total"]), **{k: float(drive[k]) for k in ACCOUNTINGS if k != "paper"}}


def segment_record(robot: Robot, p0, p1, duration: float, payload: float, law: str, efficiency: float) -> dict[str, Any]:
    """One vertical segment: its energy in every accounting (J) and its largest distance
    from the vertical line through its ends (m)."""
    e, grid, m = line_energy(robot, p0, p1, duration, payload, law=law)
    tool = np.asarray(forward_kinematics(robot, m.q))
    off = float(np.max(np.hypot(tool[:, 0] - float(p0[0]), tool[:, 1] - float(p0[1]))))
    drive = drive_record(robot, grid, m, payload, efficiency)
    return {
        "energy": {"paper": float(jnp.sum(e.total)), **{k: drive[k] for k in ACCOUNTINGS if k != "paper"}},
        "off_vertical_m": off,
        "payload": float(payload),
        "duration": float(duration),
    }


def vertical_segments(robot: Robot, spec: PalletSpec, place: Placement, efficiency: float) -> dict[str, dict[str, Any]]:
    """The four vertical segments of a case's cycle (lift and lower, loaded and empty)."""
    c, mass = spec.cycle, spec.case_mass
    pick = np.asarray(spec.pick, dtype=float)
    up_pick, up_place = approach(pick, c.approach), approach(place.pose, c.approach)
    return {
        "lift at pick": segment_record(robot, pick, up_pick, c.lift, mass, c.vertical_law, efficiency),
        "lower at place": segment_record(robot, up_place, place.pose, c.lower, mass, c.vertical_law, efficiency),
        "lift at place": segment_record(robot, place.pose, up_place, c.lift, 0.0, c.vertical_law, efficiency),
        "lower at pick": segment_record(robot, up_pick, pick, c.lower, 0.0, c.vertical_law, efficiency),
    }


def _baseline(plan: RunPlan, robot: Robot, transfer: Transfer, law: str) -> dict[str, Any]:
    base = dataclasses.replace(plan, name=law, law=law, M=None, search=None, seed=None)
    return execute_polynomial(base, robot, transfer.task)[0].record


def move_row(transfer: Transfer, record: dict, base345: dict, base4567: dict) -> dict[str, Any]:
    """One row of moves.csv: the move, its three energies, saving, feasibility, jerk."""
    t = transfer.task
    e_opt, e345, e4567 = (float(r["energy"]["sum"]["total"]) for r in (record, base345, base4567))
    jerk345 = np.maximum(np.asarray(base345["jerk"]["peak"]), 1e-12)
    limits = record["limits"]
    worst = limits.get("worst", {})
    return {
        "key": transfer.key,
        "layer": transfer.placement.layer,
        "case": transfer.placement.case,
        "leg": transfer.leg,
        "start": np.asarray(t.start).tolist(),
        "end": np.asarray(t.end).tolist(),
        "payload_kg": float(t.payload),
        "T_s": float(t.duration),
        "energy_345_J": e345,
        "energy_4567_J": e4567,
        "energy_opt_J": e_opt,
        "saving_vs_345_pct": 100.0 * (1.0 - e_opt / e345),
        "saving_vs_4567_pct": 100.0 * (1.0 - e_opt / e4567),
        "feasible": bool(record["feasible"]),
        "broken_limit": "" if record["feasible"] else f"{worst.get('limit')} of the {worst.get('joint')} at {worst.get('ratio', 0):.4g} x",
        "peak_jerk_ratio": float(np.max(np.asarray(record["jerk"]["peak"]) / jerk345)),
        "accountings": {"opt": _energies(record), "345": _energies(base345), "4567": _energies(base4567)},
    }


def _with_duration(transfer: Transfer, T: float) -> Transfer:
    return dataclasses.replace(transfer, task=transfer.task.replace(duration=jnp.asarray(float(T))))


def plan_transfers(
    plan: RunPlan,
    robot: Robot,
    moves: list[Transfer],
    store: RunStore,
    *,
    chunk: int,
    batch_size: int,
    layout: PopulationLayout = DEFAULT_LAYOUT,
    progress: Callable[[str], None] = lambda line: None,
    tag: str = "",
) -> tuple[dict[str, dict], float]:
    """The optimum of every move (key → record), planned in chunks of ``chunk`` moves
    (each one batched program) and saved as each chunk finishes; moves already in
    ``store`` with the same fingerprint are read back. Returns the records and the
    seconds spent planning now."""
    name = lambda m: m.key + tag
    fps = {name(m): plan_fingerprint(plan, robot, m.task) for m in moves}
    records: dict[str, dict] = {}
    todo = []
    for m in moves:
        found = store.load(name(m), fps[name(m)], with_z=False)
        if found is not None:
            records[name(m)] = found[0]
        else:
            todo.append(m)
    if records:
        progress(f"[pallet] {len(records)} of {len(moves)} transfers{tag} read back from {store.folder}")
    t0 = time.perf_counter()
    for i in range(0, len(todo), chunk):
        part = todo[i : i + chunk]
        outputs = plan_batch(dataclasses.replace(plan, name="pallet"), robot, [m.task for m in part], batch_size=batch_size, layout=layout)
        for m, (output, z) in zip(part, outputs, strict=True):
            record = {**output.record, "name": name(m)}
            store.save(name(m), fps[name(m)], record, z)
            records[name(m)] = record
        done = i + len(part)
        rate = (time.perf_counter() - t0) / done
        progress(f"[pallet] {done}/{len(todo)} transfers{tag} planned ({rate:.2f} s each, about {rate * (len(todo) - done):.0f} s left)")
    return records, time.perf_counter() - t0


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


def plan_pallet(
    plan: RunPlan,
    robot: Robot,
    spec: PalletSpec,
    folder: Path,
    *,
    chunk: int = 16,
    batch_size: int = 1,
    layout: PopulationLayout = DEFAULT_LAYOUT,
    progress: Callable[[str], None] = lambda line: None,
) -> dict[str, Any]:
    """Plan a pallet (see the module docstring): rows per move, segments per case,
    totals. Resumes from ``folder/moves/``."""
    moves, skipped = transfers(robot, spec)
    for reason in skipped:
        progress(f"[pallet] skipped: {reason}")
    store = RunStore(Path(folder) / "moves")
    efficiency = float(plan.energy.efficiency)
    progress(f"[pallet] {spec.name}: {len(moves) // 2} cases, {len(moves)} transfers of T = {spec.cycle.transfer:g} s, M = {plan.M}")
    records, planning_s = plan_transfers(plan, robot, moves, store, chunk=chunk, batch_size=batch_size, layout=layout, progress=progress)
    chosen = {m.key: m for m in moves}
    retiming = None
    if spec.retime == "energy_per_cycle_time":
        budget = spec.transfer_time or len(moves) * spec.cycle.transfer
        candidates: dict[str, list[tuple[float, float, bool]]] = {m.key: [] for m in moves}
        variants: dict[str, list[Transfer]] = {m.key: [] for m in moves}
        for f in RETIME_FACTORS:
            timed = [_with_duration(m, f * spec.cycle.transfer) for m in moves]
            found, seconds = (
                (records, 0.0)
                if f == 1.0
                else plan_transfers(
                    plan, robot, timed, store, chunk=chunk, batch_size=batch_size, layout=layout, progress=progress, tag=f"@{f:g}T"
                )
            )
            planning_s += seconds
            for m, t in zip(moves, timed, strict=True):
                rec = found[m.key if f == 1.0 else m.key + f"@{f:g}T"]
                candidates[m.key].append((float(t.task.duration), float(rec["energy"]["sum"]["total"]), bool(rec["feasible"])))
                variants[m.key].append(t)
                records[m.key + f"@{f:g}T"] = rec
        pick, lam = retime(candidates, budget)
        chosen = {k: variants[k][i] for k, i in pick.items()}
        records = {k: records[k + f"@{RETIME_FACTORS[i]:g}T"] for k, i in pick.items()}
        retiming = {
            "method": "Lagrangian relaxation over candidate durations, bisection on the multiplier",
            "factors": list(RETIME_FACTORS),
            "budget_s": budget,
            "multiplier_J_per_s": lam,
            "total_transfer_s": sum(float(chosen[k].task.duration) for k in chosen),
        }
    rows = []
    for m in moves:
        moved = chosen[m.key]
        rows.append(move_row(moved, records[m.key], _baseline(plan, robot, moved, "poly345"), _baseline(plan, robot, moved, "poly4567")))
    cases = {}
    for m in moves:
        p = m.placement
        if (p.layer, p.case) not in cases:
            cases[(p.layer, p.case)] = vertical_segments(robot, spec, p, efficiency)
    return {
        "rows": rows,
        "segments": {f"L{layer:02d}-C{case:02d}": seg for (layer, case), seg in cases.items()},
        "skipped": skipped,
        "planning_s": planning_s,
        "retime": retiming,
        "totals": totals(rows, cases),
    }


def totals(rows: list[dict], cases: dict[tuple[int, int], dict]) -> dict[str, Any]:
    """The pallet's energy per accounting: transfers alone and whole cycles (the vertical
    segments added), for the optimum and the two polynomial laws; kWh per pallet, Wh per
    case, savings; energy per layer."""
    out: dict[str, Any] = {"cases": len(cases), "transfers": len(rows), "feasible": all(r["feasible"] for r in rows)}
    vertical = {a: sum(s["energy"][a] for seg in cases.values() for s in seg.values()) for a in ACCOUNTINGS}
    for a in ACCOUNTINGS:
        law = {k: sum(r["accountings"][k][a] for r in rows) for k in ("opt", "345", "4567")}
        cycle = {k: v + vertical[a] for k, v in law.items()}
        out[a] = {
            "transfers_J": law,
            "vertical_J": vertical[a],
            "pallet_J": cycle,
            "pallet_kWh": {k: v / 3.6e6 for k, v in cycle.items()},
            "per_case_Wh": {k: v / 3600.0 / max(len(cases), 1) for k, v in cycle.items()},
            "saving_vs_345_pct": 100.0 * (1.0 - cycle["opt"] / cycle["345"]),
            "saving_vs_4567_pct": 100.0 * (1.0 - cycle["opt"] / cycle["4567"]),
            "transfer_saving_vs_345_pct": 100.0 * (1.0 - law["opt"] / law["345"]),
            "transfer_saving_vs_4567_pct": 100.0 * (1.0 - law["opt"] / law["4567"]),
        }
    layers = sorted({r["layer"] for r in rows})
    out["per_layer_J"] = {
        str(layer): {
            k: sum(r["accountings"][k]["paper"] for r in rows if r["layer"] == layer)
            + sum(s["energy"]["paper"] for (ly, _), seg in cases.items() if ly == layer for s in seg.values())
            for k in ("opt", "345", "4567")
        }
        for layer in layers
    }
    out["infeasible"] = [f"{r['key']}: {r['broken_limit']}" for r in rows if not r["feasible"]]
    return out


__all__ = [
    "RETIME_FACTORS",
    "move_row",
    "plan_pallet",
    "plan_transfers",
    "retime",
    "segment_record",
    "totals",
    "vertical_segments",
]
