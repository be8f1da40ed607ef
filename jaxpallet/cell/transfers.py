"""Planning many moves of one kind (a pallet's transfers): each warm-started from the
nearest move planned before or from an atlas, with the full search as the fallback; or
batched cold searches.

Neighbouring moves of a pallet differ by a case width, so their minima are close: a move
whose start is a neighbour's answer needs a short refinement, not a search
(:data:`WARM`, on a coarse grid, then the dense check and its tightenings on the full grid).
Its candidates: the atlas's interpolation (:mod:`jaxpallet.cell.atlas`) when the move lies
in the atlas's region, or the reverse of the atlas's answer when its reverse does (a return
leg run backwards), and the answer of the nearest move of the same leg planned before
(nearest in joint angles and payload); the better by fitness is refined. The full search
(the plan's own search: the ``best`` preset) runs for a move with no candidate (the first of
its leg without an atlas), and for an answer the warm-start rule rejects
(:func:`jaxpallet.cell.warm.judge`: it breaks a limit, or is more than ``accept`` above the
atlas's prediction). Every record says how its move started (``search_info.started_from``).
"""

from __future__ import annotations

import dataclasses
import hashlib
import time
from collections.abc import Callable
from pathlib import Path

import jax.numpy as jnp
import numpy as np

from jaxpallet.cell.atlas import PACKAGED as PACKAGED_ATLAS
from jaxpallet.cell.online import Planner
from jaxpallet.cell.warm import NO_CANDIDATE, judge
from jaxpallet.io.stores import RunStore, fingerprint
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import joint_boundary
from jaxpallet.motion.fourier import reverse
from jaxpallet.plan.batch import plan_batch
from jaxpallet.plan.execute import execute_fourier, problem_of
from jaxpallet.plan.runs import RunPlan, plan_fingerprint
from jaxpallet.records import RunRecord
from jaxpallet.search.evolution import SearchSpec
from jaxpallet.search.objective import population_fitness
from jaxpallet.search.refine import RefineSpec, load_refine
from jaxpallet.spec import Flag, Maybe, Nested, Real, Text, Whole, field, settings

WARM = load_refine("pallet")
"""The refinement of a warm-started move: a continuation at small widths (configs/refine/pallet.yaml)."""


@dataclasses.dataclass(frozen=True)
class PlanningSpec:
    """How a pallet's transfers are planned (the ``planning:`` block of experiment=pallet).

    Attributes:
      warm: each move from the nearest move planned before (or the atlas), the full search
        as the fallback; false: every move by the full search, in batches of ``chunk``
        moves (``vmap`` of them side by side), each batch one compiled program.
      atlas: an atlas file (experiment=atlas) to start moves from; None: none.
      refine: the warm refinement (None: :data:`WARM`).
      accept: the largest excess over the atlas's prediction a warm answer may have before
        the full search runs (relative).
      chunk, vmap: the batches of ``warm: false``.
      free_reference: with a cell, also plan every move without it (the price of clearance).
    """

    SETTING = "pallet planning setting"

    warm: bool = field(True, rule=Flag())
    atlas: str | None = field(None, rule=Maybe(Text()))
    refine: RefineSpec | None = field(None, rule=Maybe(Nested(RefineSpec)))
    accept: float = field(0.003, rule=Real(min=0.0, max=1.0))
    chunk: int = field(16, rule=Whole(min=1))
    vmap: int = field(1, rule=Whole(min=1))
    free_reference: bool = field(True, rule=Flag(), added="0.3.0")


@dataclasses.dataclass(frozen=True)
class Planned:
    """A move planned so far: its key, leg, features (q0, qf (3,) each, rad; payload/120)
    and answer."""

    key: str
    leg: str
    features: np.ndarray
    z: np.ndarray


def _features(robot: Robot, task) -> np.ndarray:
    q0, qf = joint_boundary(robot, task)
    return np.concatenate([np.asarray(q0)[:3], np.asarray(qf)[:3], [float(task.payload) / 120.0]])


def candidates(
    robot: Robot, move, planned: list[Planned], planner: Planner | None, family
) -> tuple[list[np.ndarray], list[str], float | None]:
    """A move's warm starts (decision vectors of ``family``), where each comes from, and
    the atlas's prediction (J; None when the atlas does not predict this move)."""
    starts, sources, predicted = [], [], None
    warm = None if planner is None else planner.warm_starts(move.task)
    if warm is not None:
        starts, sources, predicted = warm
    elif planner is not None:
        back = planner.warm_starts(move.task.replace(start=move.task.end, end=move.task.start))
        if back is not None:
            q0, qf = (np.asarray(b)[:3] for b in joint_boundary(robot, move.task))
            starts = [np.asarray(reverse(family, jnp.asarray(z).reshape(3, -1), qf, q0)).reshape(-1) for z in back[0]]
            sources = [f"{s} (its reverse, run backwards)" for s in back[1]]
    same = [p for p in planned if p.leg == move.leg]
    if same:
        x = _features(robot, move.task)
        near = min(same, key=lambda p: float(np.sum((p.features - x) ** 2)))
        starts.append(near.z)
        sources.append(f"{near.key} (the nearest move planned before)")
    return starts, sources, predicted


def move_plan(plan: RunPlan, move) -> RunPlan:
    """The plan of one move: the plan with the move's cell (what it must clear)."""
    return dataclasses.replace(plan, cell=move.cell)


def warm_move(plan: RunPlan, robot: Robot, move, planned: list[Planned], planner: Planner | None, planning: PlanningSpec):
    """One move: the better candidate refined, or the full search where there is none or
    the warm answer is not good enough. Returns (record, z)."""
    plan = move_plan(plan, move)
    search = SearchSpec(name=f"{plan.search.name} warm", strategy="none", min_samples=300, refine=planning.refine or WARM)
    warm_plan = dataclasses.replace(plan, search=search)
    problem = problem_of(warm_plan, robot, move.task)
    starts, sources, predicted = candidates(robot, move, planned, planner, problem.family)
    if not starts:
        return full_move(plan, robot, move, NO_CANDIDATE.reason)
    f = np.asarray(population_fitness(problem, jnp.asarray(np.stack(starts)))[0])
    best = int(np.argmin(f))
    record, z = execute_fourier(warm_plan, robot, move.task, start=starts[best], started_from=sources[best])
    decision = judge(record, predicted, planning.accept)
    return (record, z) if decision.accepted else full_move(plan, robot, move, decision.reason)


def full_move(plan: RunPlan, robot: Robot, move, reason: str):
    """A move by the plan's full search, its record saying why."""
    record, z = execute_fourier(move_plan(plan, move), robot, move.task)
    info = record.search_info
    return dataclasses.replace(
        record, search_info=dataclasses.replace(info, started_from=f"{info.started_from}: full search ({reason})")
    ), z


def planning_fingerprint(planning: PlanningSpec) -> str:
    """What of the planning changes a move's answer: warm or not, and for warm planning the
    atlas (its file's bytes: a rebuilt atlas replans), the warm refinement and ``accept``.
    Empty for ``warm: false`` (every move by the plan's own search)."""
    if not planning.warm:
        return ""
    atlas = None
    if planning.atlas is not None:
        path = PACKAGED_ATLAS if str(planning.atlas) == "default" else Path(planning.atlas)
        atlas = hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else str(path)  # (a missing file fails when loaded)
    content = {"refine": settings(planning.refine or WARM), "accept": planning.accept, "atlas": atlas}
    return "warm" + fingerprint(content, ())


def transfer_fingerprints(plan: RunPlan, robot: Robot, moves: list, planning: PlanningSpec, tag: str = "") -> dict[str, str]:
    """Each move's fingerprint (its key + ``tag`` → hash): its run plan, its task, and
    :func:`planning_fingerprint`; a saved move is read back only under the same one."""
    how = planning_fingerprint(planning)
    return {m.key + tag: plan_fingerprint(move_plan(plan, m), robot, m.task) + how for m in moves}


def plan_transfers(
    plan: RunPlan,
    robot: Robot,
    moves: list,
    store: RunStore,
    planning: PlanningSpec,
    *,
    progress: Callable[[str], None] = lambda line: None,
    tag: str = "",
) -> tuple[dict[str, RunRecord], float]:
    """The optimum of every move (key → record), each saved as it is planned; moves
    already in ``store`` with the same settings are read back. Returns the records and the
    seconds spent planning now."""
    fps = transfer_fingerprints(plan, robot, moves, planning, tag)
    records, planned, todo = {}, [], []
    for m in moves:
        found = store.load(m.key + tag, fps[m.key + tag])
        if found is None:
            todo.append(m)
            continue
        records[m.key + tag] = found[0]
        planned.append(Planned(m.key, m.leg, _features(robot, m.task), np.asarray(found[1])))
    if records:
        progress(f"[pallet] {len(records)} of {len(moves)} transfers{tag} read back from {store.folder}")
    plan_some = _warm_plan if planning.warm else _batched_plan
    t0 = time.perf_counter()
    for key, record, z in plan_some(plan, robot, todo, planned, planning, progress, tag):
        record = dataclasses.replace(record, name=key)
        store.save(key, fps[key], record, z)
        records[key] = record
    return records, time.perf_counter() - t0


def _warm_plan(plan, robot, todo, planned, planning, progress, tag):
    planner = None if planning.atlas is None else Planner(robot, M=plan.M, limits=plan.limits, atlas=planning.atlas, search=plan.search)
    t0 = time.perf_counter()
    for i, m in enumerate(todo, 1):
        t1 = time.perf_counter()
        record, z = warm_move(plan, robot, m, planned, planner, planning)
        record = dataclasses.replace(record, time=dataclasses.replace(record.time, wall_s=time.perf_counter() - t1))
        planned.append(Planned(m.key, m.leg, _features(robot, m.task), np.asarray(z)))
        yield m.key + tag, record, z
        if i % 10 == 0 or i == len(todo):
            progress(f"[pallet] {i}/{len(todo)} transfers{tag} planned, {time.perf_counter() - t0:.1f} s")


def _batched_plan(plan, robot, todo, planned, planning, progress, tag):
    t0 = time.perf_counter()
    for i in range(0, len(todo), planning.chunk):
        part = todo[i : i + planning.chunk]
        answers = plan_batch(
            dataclasses.replace(plan, name="pallet"), robot, [m.task for m in part], batch_size=planning.vmap, cells=[m.cell for m in part]
        )
        for m, (record, z) in zip(part, answers, strict=True):
            yield m.key + tag, record, z
        done = i + len(part)
        rate = (time.perf_counter() - t0) / done
        progress(f"[pallet] {done}/{len(todo)} transfers{tag} planned ({rate:.2f} s each, about {rate * (len(todo) - done):.0f} s left)")


DEFAULT_PLANNING = PlanningSpec()
"""Warm starts, no atlas."""
