"""Planning many moves of one kind (a pallet's transfers): all served at once from warm
starts, the full search or a fresh continuation for what the warm-start rule rejects; or
batched cold searches.

Neighbouring moves of a pallet differ by a case width, so their minima are close, and an
atlas of solved moves holds starts near most of them. :func:`plan_transfers` serves every
move the way the online planner serves one (:mod:`jaxpallet.cell.serve`): its candidates
are the starts of the atlases (:func:`atlas_starts`: the atlas whose region holds the move,
the loaded moves' and the return moves' atlases of the default pallet; a return leg without
one runs the loaded atlas's answers backwards), the answers of the nearest moves of its leg
planned before, and the polynomial paths; the best few are refined (:data:`WARM`, on a
coarse grid), the moves served by the cores side by side; each answer is measured on the
dense grid and judged by the warm-start rule (:func:`jaxpallet.cell.warm.judge`: within the
limits, at most ``accept`` above the atlas's prediction, or with a cell above the same
move's answer without it). A move it rejects can be served again from its own and its
neighbours' answers with a wider continuation (:data:`RESCUE`, ``planning.rounds``); what
it still rejects is served by a fresh continuation from the polynomial paths
(``planning.fresh``: :data:`FRESH`, all such moves side by side) and planned by the plan's
full search (``planning.improve``: the ``best`` preset, what ``optimize`` runs); the better
answer stands. Every record says how its move started (``search_info.started_from``) and
how it was served (``served``, ``expected_gap_pct``).
"""

from __future__ import annotations

import dataclasses
import hashlib
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import NamedTuple

import jax.numpy as jnp
import numpy as np

from jaxpallet.cell.atlas import PACKAGED as PACKAGED_ATLAS
from jaxpallet.cell.atlas import PACKAGED_RETURN, Atlas, check_atlas, load_atlas
from jaxpallet.cell.serve import LAWS, Call, Served, cores, serve_calls, with_laws
from jaxpallet.cell.warm import NO_CANDIDATE
from jaxpallet.io.stores import RunStore, fingerprint
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import joint_boundary
from jaxpallet.motion.fourier import reverse
from jaxpallet.plan.answer import feasibility_first
from jaxpallet.plan.batch import plan_batch
from jaxpallet.plan.execute import execute_fourier, problem_of
from jaxpallet.plan.runs import RunPlan, plan_fingerprint
from jaxpallet.records import RunRecord
from jaxpallet.search.evolution import SearchSpec
from jaxpallet.search.problem import Problem, resampled
from jaxpallet.search.refine import RefineSpec, load_refine
from jaxpallet.spec import Flag, Maybe, Nested, Real, Text, Whole, field, invalid, settings

WARM = load_refine("pallet")
"""The refinement of a warm-started move: a continuation at small widths (configs/refine/pallet.yaml)."""
RESCUE = load_refine("pallet_rescue")
"""The refinement of a move the warm-start rule rejected: a continuation from wider widths
(configs/refine/pallet_rescue.yaml)."""
FRESH = load_refine("pallet_fresh")
"""The fresh continuation of a move the warm starts did not serve: from the polynomial
paths, widths 100 -> 0.01 (configs/refine/pallet_fresh.yaml)."""
NEIGHBOURS = 2
"""The answers of the nearest moves of its leg accepted so far a move is served from."""
SERVING = 3
"""The version of how moves are served (a stored move served otherwise is planned anew)."""


@dataclasses.dataclass(frozen=True)
class FirstAnswer:
    """How a pallet's first answer is planned (``planning.first``): the serving of
    :class:`PlanningSpec` with these settings in place of its own and never the full search
    (``improve: false``): a pallet ready to run in about a third of the time, which the
    improvement (the planning's own settings) then brings to the planning's answers.

    Attributes:
      refined: the candidates refined a move (``planning.refined``'s place).
      rounds: the rounds the moves the rule rejected are served again.
      fresh: the moves the rule still rejects by the fresh continuation, side by side.
      free_refine: the refinement of the moves planned without the cell (None: the
        planning's ``free_refine``).
      doubt: ``planning.doubt``'s place (None: no answer is doubted).
    """

    SETTING = "pallet first-answer setting"

    refined: int = field(1, rule=Whole(min=1, max=32))
    rounds: int = field(0, rule=Whole(min=0, max=10))
    fresh: bool = field(True, rule=Flag())
    free_refine: RefineSpec | None = field(None, rule=Maybe(Nested(RefineSpec)))
    doubt: float | None = field(None, rule=Maybe(Real(min=0.0, max=1.0)))


@dataclasses.dataclass(frozen=True)
class PlanningSpec:
    """How a pallet's transfers are planned (the ``planning:`` block of experiment=pallet).

    Attributes:
      warm: each move from the nearest move planned before (or the atlas), the full search
        as the fallback; false: every move by the full search, in batches of ``chunk``
        moves (``vmap`` of them side by side), each batch one compiled program.
      atlas: an atlas file (experiment=atlas) to start moves from; None: none.
      refine: the warm refinement (None: :data:`WARM`); free_refine: the one of the moves
        planned without the cell for the price of clearance (None: ``refine``).
      accept: the largest excess over the atlas's prediction a warm answer may have before
        the move is served again (relative).
      chunk, vmap: the batches of ``warm: false``.
      free_reference: with a cell, also plan every move without it (the price of clearance).
      candidates: the warm starts a move is served from (the atlas's, the nearest moves
        accepted before, the polynomial paths); refined: how many of the best are refined.
      rounds: times the moves the rule rejected are served again from their neighbours'
        answers.
      threads: the moves are served this many at a time, one a thread (None: the
        machine's cores, at most 4).
      return_atlas: an atlas of the return moves (the pallet to the pick point, empty);
        ``default``: the packaged one; None: the return legs start from the atlas's
        answers run backwards.
      fresh: after the rounds, the moves the rule still rejects are served again by a fresh
        continuation from the polynomial paths (:data:`FRESH`, on ``fresh_samples`` cells),
        all of them side by side, and keep the better answer; fresh_samples: its grid;
        fresh_refined: how many of the two paths it refines (1: the better start).
      improve: then the moves the rule still rejects are planned by the plan's full search
        (what ``optimize`` runs), one a core, and keep the better answer; false: they keep
        their better served answer, flagged (``served``, ``expected_gap_pct``: an answer
        with the cell is held to the same move's answer without it, a lower bound, so a
        move whose clearance costs more than ``accept`` stays flagged at its optimum).
        ``experiment=pallet_fast`` serves afresh instead of searching (one refined start,
        no second round): about three times faster, some transfers higher.
      doubt: an accepted answer more than this (relative) below the atlas's prediction is
        served again by the fresh continuation too, keeping the better answer: the atlas
        does not know the move, so the basins of its starts are suspect (None: never).
      first: plan a first answer first (:class:`FirstAnswer`: no full search), write it,
        then improve it with these settings, each move keeping the better of its two
        answers (None: these settings alone); background: the improvement runs in a
        process of its own after the command has written the first answer (false: in the
        command, after the first answer).
      coarse: the midpoint cells of the grid a move is refined on (its answer is
        measured and checked on the plan's own grid and the dense grid).
    """

    SETTING = "pallet planning setting"

    warm: bool = field(True, rule=Flag())
    atlas: str | None = field(None, rule=Maybe(Text()))
    refine: RefineSpec | None = field(None, rule=Maybe(Nested(RefineSpec)))
    accept: float = field(0.003, rule=Real(min=0.0, max=1.0))
    chunk: int = field(16, rule=Whole(min=1))
    vmap: int = field(1, rule=Whole(min=1))
    free_reference: bool = field(True, rule=Flag(), added="0.3.0")
    candidates: int = field(6, rule=Whole(min=3, max=32), added="0.3.0")
    refined: int = field(2, rule=Whole(min=1, max=32), added="0.3.0")
    rounds: int = field(1, rule=Whole(min=0, max=10), added="0.3.0")
    threads: int | None = field(None, rule=Maybe(Whole(min=1, max=64)), added="0.3.0")
    return_atlas: str | None = field(None, rule=Maybe(Text()), added="0.3.0")
    improve: bool = field(True, rule=Flag(), added="0.3.0")
    coarse: int = field(150, rule=Whole(min=50, max=10000), added="0.3.0")
    free_refine: RefineSpec | None = field(None, rule=Maybe(Nested(RefineSpec)), added="0.7.0")
    fresh: bool = field(False, rule=Flag(), added="0.7.0")
    fresh_samples: int = field(300, rule=Whole(min=50, max=10000), added="0.7.0")
    fresh_refined: int = field(1, rule=Whole(min=1, max=2), added="0.7.0")
    doubt: float | None = field(None, rule=Maybe(Real(min=0.0, max=1.0)), added="0.8.0")
    first: FirstAnswer | None = field(None, rule=Maybe(Nested(FirstAnswer)), added="0.8.0")
    background: bool = field(False, rule=Flag(), fingerprinted=False, added="0.8.0")

    @property
    def first_pass(self) -> PlanningSpec:
        """The planning of the first answer: these settings with ``first``'s in their place
        and no full search (:class:`FirstAnswer`)."""
        first = self.first or FirstAnswer()
        free = first.free_refine or self.free_refine
        how = {"refined": first.refined, "rounds": first.rounds, "fresh": first.fresh, "free_refine": free, "doubt": first.doubt}
        return dataclasses.replace(self, **how, improve=False, first=None, background=False)

    @property
    def improvement(self) -> PlanningSpec:
        """The planning that improves a first answer: these settings, without ``first``."""
        return dataclasses.replace(self, first=None, background=False)

    @property
    def free(self) -> PlanningSpec:
        """The planning of the moves without the cell (the price of clearance): the warm
        refinement ``free_refine``."""
        return dataclasses.replace(self, refine=self.free_refine or self.refine)

    def check(self, prefix: str) -> None:
        """Rules between fields (``spec.from_config`` calls this last)."""
        if self.refined > self.candidates:
            raise invalid(prefix, self, "refined", f"refines more candidates than a move has ({self.candidates})")
        if self.first is not None and self.first.refined > self.candidates:
            raise invalid(f"{prefix}.first", self.first, "refined", f"refines more candidates than a move has ({self.candidates})")


@dataclasses.dataclass(frozen=True)
class Hint:
    """What is known of a move before it is served: an answer of the same move planned
    without its cell (its first warm start), that answer's energy (J: the rule's
    prediction, a lower bound of the optimum with the cell) and where it comes from."""

    z: np.ndarray
    energy: float
    source: str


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


def _nearest(robot: Robot, move, planned: list[Planned], count: int) -> list[Planned]:
    """The ``count`` moves of ``move``'s leg planned so far nearest to it (joint angles and payload)."""
    x = _features(robot, move.task)
    same = [p for p in planned if p.leg == move.leg and p.key != move.key]
    return sorted(same, key=lambda p: float(np.sum((p.features - x) ** 2)))[:count]


def atlas_starts(
    robot: Robot, move, atlases: Sequence[Atlas], family, count: int
) -> tuple[list[np.ndarray], list[str], float | None, bool]:
    """A move's starts from the atlases (decision vectors of ``family``, up to ``count``),
    where each comes from, the prediction (J; None where none predicts the move) and whether
    the move lies in a region: the candidates of the first atlas whose region holds the
    move, or where none does but one holds its reverse (a return leg without an atlas of
    its own), the reverses of that one's (run backwards; no prediction: a motion run
    backwards costs another energy)."""
    for atlas in atlases:
        if atlas.covers(move.task):
            offered, predicted = atlas.candidates(move.task, count)
            return [c.z for c in offered], [c.source for c in offered], predicted, True
    back = move.task.replace(start=move.task.end, end=move.task.start)
    for atlas in atlases:
        if atlas.covers(back):
            q0, qf = (np.asarray(b)[:3] for b in joint_boundary(robot, move.task))
            offered, _ = atlas.candidates(back, count)
            flipped = [np.asarray(reverse(family, jnp.asarray(c.z).reshape(3, -1), qf, q0)).reshape(-1) for c in offered]
            return flipped, [f"{c.source} (its reverse, run backwards)" for c in offered], None, True
    return [], [], None, False


def in_region(atlases: Sequence[Atlas], task) -> bool:
    """Whether an atlas offers starts for a move: it lies in a region, or its reverse does."""
    back = task.replace(start=task.end, end=task.start)
    return any(a.covers(task) or a.covers(back) for a in atlases)


def move_plan(plan: RunPlan, move) -> RunPlan:
    """The plan of one move: the plan with the move's cell (what it must clear)."""
    return dataclasses.replace(plan, cell=move.cell)


@dataclasses.dataclass(frozen=True)
class WarmMoves:
    """What serving a pallet's moves shares: the robot, the plan, the atlases and the
    planning settings."""

    robot: Robot
    plan: RunPlan
    atlases: tuple[Atlas, ...]
    planning: PlanningSpec

    @property
    def refine(self) -> RefineSpec:
        return self.planning.refine or WARM

    @property
    def warm(self) -> RunPlan:
        """The plan a served move is checked and recorded under: the plan, its search the
        serving refinement on the ``planning.coarse`` grid."""
        search = SearchSpec(name=f"{self.plan.search.name} warm", strategy="none", min_samples=self.planning.coarse, refine=self.refine)
        return dataclasses.replace(self.plan, search=search)

    def _problems(self, run: RunPlan, move) -> tuple[RunPlan, Problem, Problem]:
        """A move's plan under ``run`` (with its cell), its problem on the report grid and on
        the grid ``run``'s search refines on."""
        plan = move_plan(run, move)
        report = problem_of(plan, self.robot, move.task)
        return plan, report, resampled(report, plan.search.grid_for(report.family.bucket, report.grid.size))

    def call(self, move, warm: list[tuple[np.ndarray, str]], hint: Hint | None = None) -> Call:
        """A move's :class:`~jaxpallet.cell.serve.Call`: the atlas's starts, then ``warm``
        (answers of moves planned before, nearest first), then the polynomial paths, the
        list cut or padded (with its first entry) to ``planning.candidates``."""
        plan, report, coarse = self._problems(self.warm, move)
        k = self.planning.candidates
        starts, sources, predicted, inside = atlas_starts(self.robot, move, self.atlases, report.family, k)
        if hint is not None:  # the same move without the cell: the first start, and a lower bound of the optimum
            warm, predicted, inside = [(hint.z, hint.source), *warm], hint.energy, True
        keep = max(0, k - len(LAWS) - len(warm))
        starts, sources = starts[:keep] + [z for z, _ in warm], sources[:keep] + [s for _, s in warm]
        starts, sources = with_laws(report, starts[: k - len(LAWS)], sources[: k - len(LAWS)], k)
        return Call(move.task, plan, coarse, report, starts, tuple(sources), predicted, inside)

    @property
    def fresh(self) -> RunPlan:
        """The plan a fresh continuation is checked and recorded under: the plan, its search
        :data:`FRESH` on the ``planning.fresh_samples`` grid."""
        search = SearchSpec(name=f"{self.plan.search.name} fresh", strategy="none", min_samples=self.planning.fresh_samples, refine=FRESH)
        return dataclasses.replace(self.plan, search=search)

    def fresh_call(self, move, hint: Hint | None = None) -> Call:
        """A move's fresh :class:`~jaxpallet.cell.serve.Call`: the polynomial paths as its
        candidates, on the fresh grid; held to the same prediction as its warm call."""
        plan, report, coarse = self._problems(self.fresh, move)
        starts, sources = with_laws(report, [], [], len(LAWS))
        if hint is not None:
            predicted, inside = hint.energy, True
        else:
            predicted, inside = atlas_starts(self.robot, move, self.atlases, report.family, 1)[2:]
        return Call(move.task, plan, coarse, report, starts, tuple(sources), predicted, inside)

    def serve(self, calls: list[Call], spec: RefineSpec, refined: int | None = None) -> list[Served]:
        """Serve calls side by side (:func:`~jaxpallet.cell.serve.serve_calls`) with the
        refinement ``spec``, the ``refined`` best candidates of each (None:
        ``planning.refined``), grouped by shape (with a cell or without)."""
        out: dict[int, Served] = {}
        refined = refined or self.planning.refined
        for kind in (True, False):
            index = [i for i, c in enumerate(calls) if (c.plan.cell is not None) is kind]
            group = [calls[i] for i in index]
            served = serve_calls(self.robot, group, spec, refined, self.planning.accept, STRATEGY, self.planning.threads)
            out.update(zip(index, served, strict=True))
        return [out[i] for i in range(len(calls))]


STRATEGY = "atlas + optax lbfgs"
"""What a served transfer's record names as its strategy."""


def rank(record: RunRecord) -> tuple[bool, float]:
    """A move's record's :func:`~jaxpallet.plan.answer.feasibility_first` key (lower: better)."""
    return feasibility_first(record.feasible, record.total, record.limits.worst.ratio)


def better_record(a: RunRecord | None, b: RunRecord | None) -> RunRecord | None:
    """The better of two records of one move by :func:`rank` (ties, and a missing second,
    keep the first)."""
    return a if b is None or (a is not None and rank(a) <= rank(b)) else b


def _better(a: Served, b: Served) -> Served:
    """The better of two answers of one move (:func:`better_record`: ties keep the first)."""
    return a if better_record(a.record, b.record) is a.record else b


def _atlas_files(planning: PlanningSpec) -> tuple[Path | None, Path | None]:
    """The files of ``planning.atlas`` and ``planning.return_atlas`` (``default``: the
    packaged ones; None: none)."""
    named = ((planning.atlas, PACKAGED_ATLAS), (planning.return_atlas, PACKAGED_RETURN))
    return tuple(None if name is None else packaged if str(name) == "default" else Path(name) for name, packaged in named)


def planning_atlases(planning: PlanningSpec) -> tuple[Atlas, ...]:
    """The atlases a pallet's moves start from: ``planning.atlas`` and ``planning.return_atlas``."""
    return tuple(load_atlas(path) for path in _atlas_files(planning) if path is not None)


def planning_fingerprint(planning: PlanningSpec) -> str:
    """What of the planning changes a move's answer: warm or not, and for warm planning the
    atlas (its file's bytes: a rebuilt atlas replans), the warm refinement and ``accept``.
    Empty for ``warm: false`` (every move by the plan's own search)."""
    if not planning.warm:
        return ""
    digest = lambda p: hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else str(p)  # (a missing file fails when loaded)
    atlas, back = (None if path is None else digest(path) for path in _atlas_files(planning))
    content = {"refine": settings(planning.refine or WARM), "accept": planning.accept, "atlas": atlas, "serve": SERVING}
    content |= {"candidates": planning.candidates, "refined": planning.refined, "rounds": planning.rounds, "coarse": planning.coarse}
    content |= {} if back is None else {"return_atlas": back}
    content |= {"improve": planning.improve, "fresh": settings(FRESH) if planning.fresh else None}
    afresh = planning.fresh or planning.doubt is not None
    content |= {"fresh_samples": planning.fresh_samples, "fresh_refined": planning.fresh_refined} if afresh else {}
    content |= {} if planning.doubt is None else {"doubt": planning.doubt, "fresh_settings": settings(FRESH)}
    return "warm" + fingerprint(content, ())


def transfer_fingerprints(plan: RunPlan, robot: Robot, moves: list, planning: PlanningSpec, tag: str = "") -> dict[str, str]:
    """Each move's fingerprint (its key + ``tag`` → hash): its run plan, its task, and
    :func:`planning_fingerprint`; a saved move is read back only under the same one."""
    how = planning_fingerprint(planning)
    return {m.key + tag: plan_fingerprint(move_plan(plan, m), robot, m.task) + how for m in moves}


class PlannedMoves(NamedTuple):
    """What :func:`plan_transfers` gives: each move's record and answer (its decision
    vector), by key (with the tag), and the seconds spent planning now."""

    records: dict[str, RunRecord]
    z: dict[str, np.ndarray]
    seconds: float


def plan_transfers(
    plan: RunPlan,
    robot: Robot,
    moves: list,
    store: RunStore,
    planning: PlanningSpec,
    *,
    progress: Callable[[str], None] = lambda line: None,
    tag: str = "",
    hints: Mapping[str, Hint] | None = None,
) -> PlannedMoves:
    """The optimum of every move, each saved as it is planned; moves already in ``store``
    with the same settings are read back. ``hints``: per move key, the same move planned
    without its cell (warm planning serves the move from it first, and holds its answer to
    that energy). Returns the records, the answers and the seconds spent planning now."""
    fps = transfer_fingerprints(plan, robot, moves, planning, tag)
    if hints is not None:  # (an answer then depends on its hint: the move planned without the cell)
        hinted = {m.key + tag: hints[m.key] for m in moves if m.key in hints}
        fps = {k: fp + ("+" + fingerprint({}, np.asarray(hinted[k].z)) if k in hinted else "") for k, fp in fps.items()}
    records, zs, planned, todo = {}, {}, [], []
    for m in moves:
        found = store.load(m.key + tag, fps[m.key + tag])
        if found is None:
            todo.append(m)
            continue
        records[m.key + tag], zs[m.key + tag] = found[0], np.asarray(found[1])
        planned.append(Planned(m.key, m.leg, _features(robot, m.task), np.asarray(found[1])))
    if records:
        progress(f"[pallet] {len(records)} of {len(moves)} transfers{tag} read back from {store.folder}")
    t0 = time.perf_counter()
    some = (
        _warm_plan(plan, robot, todo, planned, planning, progress, tag, hints or {})
        if planning.warm
        else _batched_plan(plan, robot, todo, planning, progress, tag)
    )
    for key, record, z in some:
        record = dataclasses.replace(record, name=key)
        store.save(key, fps[key], record, z)
        records[key], zs[key] = record, np.asarray(z)
    if todo:
        progress(f"[pallet] {len(todo)}/{len(todo)} transfers{tag} planned, {time.perf_counter() - t0:.1f} s")
    return PlannedMoves(records, zs, time.perf_counter() - t0)


def _warm_plan(plan, robot, todo, planned, planning, progress, tag, hints):
    """Serve every move at once (:class:`WarmMoves`): round 1 from the atlas (and the moves
    read back); then, up to ``planning.rounds`` times, the moves the warm-start rule rejected
    (or that had no warm start) again, from the answers of the nearest moves of their leg
    accepted so far and their own answer; without an atlas the first move of each leg
    without a warm start by the full search (not counted as a round). Then
    (``planning.fresh``) the moves still rejected, and (``planning.doubt``) the accepted
    moves far below their prediction, by the fresh continuation, side by side
    (:func:`_served_afresh`), and (``planning.improve``) those still rejected by the full
    search, each keeping the better answer (:func:`_improved`; a move no warm start reached
    is searched whatever ``improve`` says); a move still rejected keeps its better answer,
    and its record says why (``served``, ``expected_gap_pct``)."""
    atlases = planning_atlases(planning)
    for atlas in atlases:
        check_atlas(atlas, robot, plan.limits, plan.M)
    moves = WarmMoves(robot, plan, atlases, planning)
    t0 = time.perf_counter()
    served: dict[str, Served] = {}
    accepted = list(planned)  # (moves read back count as accepted)
    pending = list(todo)
    round_ = 0
    while pending and round_ <= planning.rounds:
        warm = {m.key: _warm_starts(robot, m, accepted, served.get(m.key)) for m in pending}
        ready = [m for m in pending if warm[m.key] or m.key in hints or in_region(atlases, m.task)]
        if not ready:  # no atlas, nothing planned yet: the first move of each leg by the full search
            for m, record, z in _first_of_each_leg(plan, robot, pending, planning.threads):
                accepted.append(Planned(m.key, m.leg, _features(robot, m.task), np.asarray(z)))
                pending.remove(m)
                yield m.key + tag, record, z
            continue
        calls = [moves.call(m, warm[m.key], hints.get(m.key)) for m in ready]
        for m, one in zip(ready, moves.serve(calls, moves.refine if not round_ else RESCUE), strict=True):
            served[m.key] = one if m.key not in served else _better(served[m.key], one)
            if served[m.key].decision.accepted:
                accepted.append(Planned(m.key, m.leg, _features(robot, m.task), np.asarray(served[m.key].answer.z)))
        pending = [m for m in pending if m.key not in served or not served[m.key].decision.accepted]
        done = f"{len(todo) - len(pending)}/{len(todo)}"
        progress(f"[pallet] round {round_ + 1}: {done} transfers{tag} accepted, {time.perf_counter() - t0:.1f} s")
        round_ += 1
    doubted = [m for m in todo if m.key in served and _doubted(served[m.key], planning.doubt)]
    afresh = (pending if planning.fresh else []) + doubted
    if afresh:
        _served_afresh(moves, afresh, served, hints)
        pending = [m for m in pending if not served[m.key].decision.accepted]  # (a doubted move stays accepted)
        done = f"{len(todo) - len(pending)}/{len(todo)}"
        why = f" ({len(doubted)} of them more than {100 * planning.doubt:g}% below their prediction)" if doubted else ""
        progress(f"[pallet] {len(afresh)} transfers{tag} served afresh{why}, {done} accepted, {time.perf_counter() - t0:.1f} s")
    searched = pending if planning.improve else [m for m in pending if m.key not in served]  # (a move with no answer is searched)
    improved = _improved(plan, robot, searched, served, planning.threads)
    if improved:
        progress(f"[pallet] {len(improved)} transfers{tag} the rule rejected, by the full search, {time.perf_counter() - t0:.1f} s")
    for m in todo:
        if m.key in improved:
            yield m.key + tag, *improved[m.key]
        elif m.key in served:
            yield m.key + tag, served[m.key].record, served[m.key].answer.z


def _doubted(served: Served, doubt: float | None) -> bool:
    """Whether an accepted answer lies more than ``doubt`` (relative; None: never) below
    its prediction: the atlas does not know the move, so the basins of its starts are suspect."""
    excess = served.decision.excess
    return doubt is not None and served.decision.accepted and excess is not None and excess < -doubt


def _served_afresh(moves: WarmMoves, pending: list, served: dict[str, Served], hints: Mapping[str, Hint]) -> None:
    """Serve ``pending`` again by the fresh continuation (:meth:`WarmMoves.fresh_call`, all
    side by side), each keeping the better of that and its served answer in ``served`` (a
    fresh answer's ``started_from`` says why it ran)."""
    calls = [moves.fresh_call(m, hints.get(m.key)) for m in pending]
    for m, one in zip(pending, moves.serve(calls, FRESH, moves.planning.fresh_refined), strict=True):
        before = served.get(m.key)
        why = NO_CANDIDATE.reason if before is None else before.decision.reason
        if before is not None and before.decision.accepted:  # (a doubted answer: far below its prediction)
            why = f"the warm answer is {-100 * before.decision.excess:.2f}% below the atlas's prediction"
        one = dataclasses.replace(one, record=_searched(one.record, why, how="fresh continuation"))
        served[m.key] = one if before is None else _better(before, one)


def _improved(plan: RunPlan, robot: Robot, moves: list, served: dict[str, Served], threads: int | None) -> dict[str, tuple]:
    """The moves the warm-start rule still rejects (or that no warm start reached), each by
    the plan's full search (:func:`_full_searches`), each keeping the better of that and its
    served answer (:func:`~jaxpallet.plan.answer.feasibility_first`): key -> (record, z); the
    record says what it was improved from and why."""
    out = {}
    for m, (record, z) in zip(moves, _full_searches(plan, robot, moves, threads), strict=True):
        before = served.get(m.key)
        if before is None:  # never served: no warm start reached it
            out[m.key] = (_searched(record, "no warm start: no atlas holds the move and no move of its leg was accepted"), z)
        elif rank(record) < rank(before.record):
            why = f"{before.decision.reason}; served {before.record.total:.3f} J from {before.answer.source}"
            gap = before.record.search_info.expected_gap_pct
            out[m.key] = (_searched(record, why, served=before.decision.verdict, expected_gap_pct=gap), z)
        else:
            out[m.key] = (before.record, before.answer.z)
    return out


def _full_searches(plan: RunPlan, robot: Robot, moves: list, threads: int | None) -> list[tuple[RunRecord, np.ndarray]]:
    """Each move by the plan's full search (what ``optimize`` runs), one search a thread,
    the moves split over the cores (``threads``; None: :func:`~jaxpallet.cell.serve.cores`)."""
    if not moves:
        return []
    search = lambda m: execute_fourier(move_plan(plan, m), robot, m.task)
    with ThreadPoolExecutor(min(len(moves), threads or cores())) as pool:
        return list(pool.map(search, moves))


def _searched(record: RunRecord, why: str, how: str = "full search", **info) -> RunRecord:
    """A search's record (``how``: the full search, or the fresh continuation), its
    ``started_from`` saying why it ran (and ``info`` more fields)."""
    started = f"{record.search_info.started_from}: {how} ({why})"
    return dataclasses.replace(record, search_info=dataclasses.replace(record.search_info, started_from=started, **info))


def _warm_starts(robot: Robot, move, accepted: list[Planned], before: Served | None) -> list[tuple[np.ndarray, str]]:
    """A move's warm starts besides the atlas's: its own answer of the round before (if
    any), then the answers of the :data:`NEIGHBOURS` nearest moves of its leg accepted so far."""
    own = [] if before is None else [(before.answer.z, before.answer.source)]
    return own + [(p.z, f"{p.key} (the nearest move planned before)") for p in _nearest(robot, move, accepted, NEIGHBOURS)]


def _first_of_each_leg(plan: RunPlan, robot: Robot, pending: list, threads: int | None):
    """The first pending move of each leg by the plan's full search (:func:`_full_searches`): (move, record, z)."""
    firsts = list({m.leg: m for m in reversed(pending)}.values())[::-1]
    for m, (record, z) in zip(firsts, _full_searches(plan, robot, firsts, threads), strict=True):
        yield m, _searched(record, NO_CANDIDATE.reason), z


def _batched_plan(plan, robot, todo, planning, progress, tag):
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
