"""The online planner: a minimum-energy move within a deadline, from an atlas of solved moves.

A palletizing cell decides each place pose as the case arrives, so the plan must come
while the robot is still moving, and no call may block. :class:`Planner` keeps its
compiled programs; each :meth:`Planner.plan` call

1. finds the move's joint angles (inverse kinematics, the joints' ranges) and its cell
   (``obstacles``: the stack as it stands, or a :class:`~jaxpallet.model.geometry.Cell`);
2. takes its candidates (:meth:`Planner.candidates`): the moves it has learnt near this
   one, the atlas's (:meth:`~jaxpallet.cell.atlas.Atlas.candidates`: the interpolation of
   the cell's corners and each corner's basins; outside the region the nearest nodes'),
   and the 3-4-5 and 4-5-6-7 paths;
3. serves the call as a pallet's transfers are served (:mod:`jaxpallet.cell.serve`): scores
   them all and refines the best few (``refined``) side by side, one a core
   (:func:`~jaxpallet.cell.serve.serve_side_by_side`: the candidates' fitness, then the
   refinement of ``configs/refine/online.yaml`` under the limits, with a cell
   ``configs/refine/online_cell.yaml`` under its clearance too, each candidate's on a
   thread of its own), with an
   evaluation budget that the time left to the deadline allows (:class:`Costs`: what an
   evaluation and the check cost in this planner's calls so far), and reports the answer
   :func:`jaxpallet.plan.answer.checked_answer` decides, as every run does: the refined
   candidates, lowest first, measured on the report grid and against every limit on the
   dense grid until one is within the limits or no further check fits before the
   deadline; at worst the better polynomial path within the limits. With a cell, an
   answer that breaks a limit (most often the clearance, by a fraction of a millimetre
   where the case rides the margin down to its place) is tightened once where the time
   left allows, and if it still breaks one, the call returns the first polynomial law that
   clears the cell within the limits, as it is or lifted at its middle
   (:func:`~jaxpallet.cell.detour.clearing_law`; ``fallback = "polynomial"``), deadline
   or not: a motion through the stack is never returned while one clears it;
4. judges the answer by the warm-start rule (:func:`jaxpallet.cell.warm.judge`: within the
   limits and at most ``accept`` above the atlas's prediction) and returns it whatever the
   verdict: a :class:`~jaxpallet.Result` as :func:`jaxpallet.optimize` gives, whose
   ``record.search_info`` says how it was served (``served``), where it started
   (``started_from``) and how far above the optimum it expects to be
   (``expected_gap_pct``, its excess over the prediction). It never runs the full search.

A move the rule rejects is queued with its cell; :meth:`Planner.improve` (or, with
``background=True``, a worker thread while the cell idles) plans it by the full search
(:func:`jaxpallet.optimize`, the ``best`` preset, clear of that cell) and the planner
learns the answer: the same or a neighbouring move is served from it next time.
:attr:`Planner.last` holds the last call's time, stage by stage.

A planner's first call of a kind (without or with a cell) compiles its programs (seconds,
or a cache hit) and times them once more; the deadline holds from the second call on.
"""

from __future__ import annotations

import dataclasses
import math
import queue
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import jax.numpy as jnp
import numpy as np

from jaxpallet.cell.atlas import Atlas, check_atlas, coordinates, load_atlas
from jaxpallet.cell.detour import DETOURS, clearing_law, law_record
from jaxpallet.cell.serve import LAWS, Call, answer_of, cores, record_of, refined_of, serve_side_by_side, verdict, with_laws
from jaxpallet.cell.warm import OUTSIDE, Decision
from jaxpallet.model.geometry import Box, Cell
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task, check_ends_clear, joint_boundary, task_from_config
from jaxpallet.motion.fourier import check_order, samples_for_order
from jaxpallet.plan.answer import Answer, tightened
from jaxpallet.plan.api import Result, optimize
from jaxpallet.plan.runs import RunPlan, limits_spec, run_plan, search_spec
from jaxpallet.records import Fallback, RunRecord, Timing
from jaxpallet.search.evolution import SearchSpec
from jaxpallet.search.problem import Problem, for_one, make_problem, retarget
from jaxpallet.search.programs import prefetch
from jaxpallet.search.refine import UNBUDGETED, RefineSpec, engine_settings, load_refine, refine_program, schedule

_STOP = object()
"""What :meth:`Planner.close` queues to stop the background worker."""


def planned_evaluations(spec: RefineSpec) -> float:
    """The evaluations a refinement's whole schedule is planned to take: 1.5 a step (the
    line search's trials), and each stage's exact check."""
    return (1.5 * spec.iterations + 1) * spec.stages


@dataclasses.dataclass(frozen=True)
class PlanTiming:
    """One :meth:`Planner.plan` call's seconds: checking the settings, inverse kinematics
    and the cell, gathering the candidates, scoring and refining them, measuring the answer
    (the dense check), the record, and the whole call; its deadline, and whether it was
    kept."""

    setup_s: float = 0.0
    lookup_s: float = 0.0
    refine_s: float = 0.0
    check_s: float = 0.0
    record_s: float = 0.0
    total_s: float = 0.0
    deadline_s: float = 0.0

    @property
    def within_deadline(self) -> bool:
        return self.total_s <= self.deadline_s


class Costs:
    """What a call's steps cost on this machine, learnt from the calls so far: the seconds
    of one evaluation of the refinement (scoring included: the refinement's wall time over
    all its candidates' evaluations, so an evaluation costs less where the candidates run
    side by side) and of the check and record after it
    (running means, 0.3 the weight of the newest call; the first call compiles, and times
    its steps by running them once more). From them, the evaluations a call can afford
    before its deadline."""

    WEIGHT = 0.3
    FLOOR = 6  # the fewest evaluations a call gets: the start's exact check and a few steps
    SAFETY = 0.7  # the share of the time left that the refinement may plan to use
    SPREAD = 1.5  # the check and record's time, planned for: this many times their mean

    def __init__(self) -> None:
        self.evaluation_s: float | None = None
        self.after_s: float | None = None

    @property
    def check_s(self) -> float:
        """The time a further dense check is planned to take (0 until known)."""
        return 0.0 if self.after_s is None else self.SPREAD * self.after_s

    def tightening_s(self, spec: RefineSpec, threads: int) -> float:
        """The time a tightening by ``spec`` is planned to take (inf until the costs are
        known): its evaluations (:func:`planned_evaluations`) on one thread
        (an evaluation of a call's refinement, its candidates on ``threads`` side by side,
        costs ``evaluation_s`` of the call's time), and its check."""
        if self.evaluation_s is None or self.after_s is None:
            return math.inf
        return planned_evaluations(spec) * threads * self.evaluation_s + self.check_s

    def _mean(self, old: float | None, new: float) -> float:
        return new if old is None else (1 - self.WEIGHT) * old + self.WEIGHT * new

    @staticmethod
    def _timed(again: Callable[[], Any]) -> tuple[float, Any]:
        t = time.perf_counter()
        out = again()
        return time.perf_counter() - t, out

    def refined(self, seconds: float, evaluations: int, again: Callable[[], Any]) -> None:
        """A call's refinement took ``seconds`` for ``evaluations``; on the first call
        (compiling) ``again()`` runs it once more to time it."""
        if self.evaluation_s is None:
            seconds, (_, result, _) = self._timed(again)
            evaluations = int(np.sum(result.evaluations))
        self.evaluation_s = self._mean(self.evaluation_s, seconds / max(1, evaluations))

    def finished(self, seconds: float, again: Callable[[], Any]) -> None:
        """A call's check and record took ``seconds``; on the first call ``again()`` runs
        the check once more to time it."""
        if self.after_s is None:
            seconds = self._timed(again)[0]
        self.after_s = self._mean(self.after_s, seconds)

    def budget(self, left: float) -> int | None:
        """The evaluations (all candidates') that fit in ``left`` s (None until the costs
        are known)."""
        if self.evaluation_s is None or self.after_s is None:
            return None
        return int(self.SAFETY * (left - self.SPREAD * self.after_s) / self.evaluation_s)


@dataclasses.dataclass(frozen=True)
class Learned:
    """A move the planner planned by the full search: its atlas coordinates, answer and
    energy, and the cell it cleared (None: none)."""

    x: np.ndarray
    z: np.ndarray
    energy: float
    cell: Cell | None = None


@dataclasses.dataclass(frozen=True)
class Queued:
    """A move the rule did not accept, queued for :meth:`Planner.improve`: the move and the
    cell its call had to clear (None: none)."""

    task: Task
    cell: Cell | None = None


def _cell_of(obstacles: Cell | Sequence[Box] | None, capacity: int) -> Cell | None:
    """A call's cell: a :class:`Cell` (its obstacles padded to the planner's capacity), a
    sequence of boxes (the empty gripper, the default margin), or None."""
    if obstacles is None:
        return None
    cell = obstacles if isinstance(obstacles, Cell) else Cell(obstacles=tuple(obstacles))
    return dataclasses.replace(cell, capacity=max(capacity, cell.capacity or 0, -(-len(cell.obstacles) // 8) * 8))


class Planner:
    """Plans moves within a deadline, from an atlas (see the module docstring).

    Args:
      robot: the robot (``jaxpallet.load_robot()``).
      M: the Fourier law's order.
      limits: what the plans respect (None: the robot's speed and torque limits).
      atlas: an :class:`~jaxpallet.cell.atlas.Atlas`, the path of one, ``"default"``, or
        None (then only the polynomial paths and what it learns).
      search: the full search of :meth:`improve` (and of an atlas build).
      refine: the online refinement (None: ``configs/refine/online.yaml``).
      refine_cell: the refinement of a call with obstacles (None:
        ``configs/refine/online_cell.yaml``); tighten: the tightening of such a call's answer
        where it breaks a limit (None: ``configs/refine/online_tighten.yaml``).
      samples: the report grid (None: max(1000, 8 M), as :func:`jaxpallet.optimize`).
      coarse: the refinement's grid (None: max(300, 4 M)).
      accept: the largest excess of an answer over the atlas's prediction the warm-start
        rule accepts (relative).
      deadline_ms: a call's budget (each call may set its own; inf: none, the whole refinement
        schedule runs and the same call gives the same answer).
      candidates: the candidates scored per call (learnt moves, the atlas's, the
        polynomial paths); refined: how many of the best are refined.
      threads: the threads a call refines its candidates on, side by side (None: one a core,
        at most ``refined``; 1: in turn, leaving the other cores to the caller).
      cell_capacity: obstacles a call's cell holds (more are allowed: they compile anew).
      learn: queue the moves the rule rejects for :meth:`improve`.
      background: improve queued moves in a worker thread (it shares the cores with the
        calls: for a cell's idle time); :meth:`close` stops it, as does leaving a ``with``
        block (``with Planner(...) as planner:``).
    """

    def __init__(
        self,
        robot: Robot,
        *,
        M: int = 8,
        limits: Any = None,
        atlas: Atlas | str | Path | None = None,
        search: str | Mapping | SearchSpec = "best",
        refine: RefineSpec | None = None,
        refine_cell: RefineSpec | None = None,
        tighten: RefineSpec | None = None,
        samples: int | None = None,
        coarse: int | None = None,
        accept: float = 0.005,
        deadline_ms: float = 150.0,
        candidates: int = 6,
        refined: int = 2,
        threads: int | None = None,
        cell_capacity: int = 16,
        learn: bool = True,
        background: bool = False,
    ):
        self.robot, self.M, self.limits = robot, check_order(M), limits_spec(limits)
        self.atlas = load_atlas(atlas) if isinstance(atlas, str | Path) else atlas
        if self.atlas is not None:
            check_atlas(self.atlas, robot, self.limits, self.M)
        self.search, self.refine = search_spec(search), refine or load_refine("online")
        self.accept, self.deadline_ms = float(accept), float(deadline_ms)
        self.samples = samples or samples_for_order(self.M)
        self.coarse = coarse or max(300, 4 * self.M)
        self.count, self.refined, self.capacity, self.learn = int(candidates), int(refined), int(cell_capacity), bool(learn)
        self.threads = max(1, min(self.refined, cores() if threads is None else int(threads)))
        self.refine_cell = refine_cell or load_refine("online_cell")
        self.online_search = SearchSpec(name="online", strategy="none", refine=self.refine)
        self.cell_search = SearchSpec(name="online", strategy="none", refine=self.refine_cell)
        self.tighten = tighten or load_refine("online_tighten")
        self.tighten_search = SearchSpec(name="online tightening", strategy="none", refine=self.tighten)
        self.learned: list[Learned] = []
        self.queue: queue.Queue[Queued] = queue.Queue()
        self._templates: dict[tuple[float, bool], tuple[Problem, Problem]] = {}
        self._lock = threading.Lock()
        self.last = PlanTiming()
        self._costs: dict[bool, Costs] = {}  # by whether the call has a cell (its evaluations cost more)
        self._worker = None
        self._pool: ThreadPoolExecutor | None = None
        if background:
            self._worker = threading.Thread(target=self._improve_forever, name="jaxpallet-improve", daemon=True)
            self._worker.start()

    # ------------------------------------------------------------------------- a call

    def plan(
        self,
        start: Any,
        end: Any,
        *,
        payload: float = 0.0,
        duration: float = 3.0,
        name: str | None = None,
        deadline_ms: float | None = None,
        obstacles: Cell | Sequence[Box] | None = None,
    ) -> Result:
        """The minimum-energy move from pose ``start`` to pose ``end`` ((X, Y, Z, Φ), m and
        rad) carrying ``payload`` kg in ``duration`` s, rest to rest, clear of
        ``obstacles`` (a :class:`~jaxpallet.model.geometry.Cell`, or boxes the empty gripper
        must clear), within ``deadline_ms`` (None: the planner's): a
        :class:`~jaxpallet.Result` as :func:`jaxpallet.optimize` gives (see the module
        docstring for what its record says).

        Raises:
          ConfigError, UnreachablePoseError: a bad pose, payload or duration, or an end
            inside an obstacle (one line).
        """
        t0 = time.perf_counter()
        deadline = (self.deadline_ms if deadline_ms is None else float(deadline_ms)) / 1000.0
        task = task_from_config({"name": name or "online move", "start": start, "end": end, "duration": duration, "payload": payload})
        boundary = joint_boundary(self.robot, task)
        cell = _cell_of(obstacles, self.capacity)
        if cell is not None:
            check_ends_clear(self.robot, task, cell, boundary)
        coarse, report = self._problems(task, boundary, cell)
        t1 = time.perf_counter()
        starts, sources, predicted, inside = self.candidates(task, coarse, cell)
        t2 = time.perf_counter()
        costs = self._costs.setdefault(cell is not None, Costs())
        search = self.online_search if cell is None else self.cell_search
        sched = self._schedule(costs, t0 + deadline - t2, search.refine, cell is not None)
        plan = run_plan(M=self.M, search=search, limits=self.limits, samples=self.samples, name=task.name, cell=cell)
        call = Call(task, plan, coarse, report, starts, tuple(sources), predicted, inside)
        serve = lambda: serve_side_by_side(coarse, starts, sched, search.refine, self.refined, self._threads())
        f, result, best = serve()
        t3 = time.perf_counter()
        costs.refined(t3 - t2, int(np.sum(result.evaluations)), serve)
        refined = refined_of(call, f, result, best)
        choose = lambda by: answer_of(call, refined.tried, tighten=False, deadline=by)  # (a cell's call tightens below)
        answer = choose(t0 + deadline - costs.check_s)
        t_checked = time.perf_counter()
        law = None
        if cell is not None and not answer.feasible:
            answer, law = self._cleared(call, answer, costs, t0 + deadline)
        elif cell is not None and costs.after_s is None:  # a first call compiles what a later one may need
            self._compile_fixes(call, answer)
        t4 = time.perf_counter()
        strategy = "atlas + optax lbfgs" if self.atlas is not None else "polynomial + optax lbfgs"
        record = record_of(self.robot, call, refined, answer, strategy, Timing(run_s=t3 - t2))
        if law is not None:  # no refined answer clears the cell: the law that does
            plan, info = law[0], dataclasses.replace(record.search_info, started_from=law[0].name, fallback=Fallback.POLYNOMIAL)
            record = dataclasses.replace(law[1], search_info=info, time=record.time)
        record = self._served(call, record)
        t5 = time.perf_counter()
        costs.finished(t_checked - t3 + t5 - t4, lambda: choose(np.inf))  # (the regular check and record)
        self.last = PlanTiming(t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4, t5 - t0, deadline)
        record = dataclasses.replace(record, time=dataclasses.replace(record.time, wall_s=t5 - t0))
        return Result(self.robot, task, plan, record, None if law is not None else answer.z, boundary=boundary)

    def _threads(self) -> ThreadPoolExecutor:
        """The threads a call's candidates are refined on (:attr:`threads`), side by side."""
        with self._lock:
            if self._pool is None:
                self._pool = ThreadPoolExecutor(self.threads, thread_name_prefix="jaxpallet-online")
            return self._pool

    def _cleared(self, call: Call, answer: Answer, costs: Costs, deadline: float) -> tuple[Answer, tuple[RunPlan, RunRecord] | None]:
        """A call with a cell whose answer breaks a limit (most often the clearance, by a
        fraction of a millimetre near the place): the answer tightened once where the time
        left allows it (:func:`~jaxpallet.plan.answer.tightened`: one refinement of it and
        its check); where it still breaks one, the first polynomial law that clears the cell
        within the limits, as it is or its path lifted at the middle
        (:func:`~jaxpallet.cell.detour.clearing_law`): its plan and record. A motion
        through the stack is never returned while a law clears it, deadline or not."""
        if time.perf_counter() + costs.tightening_s(self.tighten, self.threads) < deadline:
            answer = tightened(dataclasses.replace(call.plan, search=self.tighten_search), call.report, call.coarse, answer)
        if answer.feasible:
            return answer, None
        return answer, clearing_law(call.plan, self.robot, call.task, call.plan.cell, LAWS)

    def _compile_fixes(self, call: Call, answer: Answer) -> None:
        """What a call with a cell runs where its answer breaks a limit (:meth:`_cleared`),
        compiled on the first such call (the deadline holds from the second on): the
        tightening's refinement, in the background, and the laws, plain and lifted."""
        prefetch(refine_program, engine_settings(self.tighten), for_one(call.coarse), jnp.asarray(answer.z), schedule(self.tighten))
        for law in LAWS:
            for height in (0.0, DETOURS[0]):
                law_record(call.plan, self.robot, call.task, call.plan.cell, law, height)

    def _schedule(self, costs: Costs, left: float, spec: RefineSpec, cell: bool = False):
        """The refinement ``spec``'s schedule for a call with ``left`` seconds to its
        deadline: its evaluation budget what the time left allows after the check and the
        record (:class:`Costs`; the spec's own budget, if any, where that is smaller). With a
        ``cell`` a budget short of the whole schedule shortens its steps instead of cutting
        it off: every stage and every augmented-Lagrangian round still runs (cut off in its
        first stage, the answer was left inside the margin)."""
        sched = schedule(spec)
        budget = costs.budget(left) if np.isfinite(left) else None
        if budget is None:
            return sched
        cap = spec.evaluations or UNBUDGETED  # each candidate its share of the call's
        share = min(cap, max(Costs.FLOOR, budget // self.refined))
        whole = planned_evaluations(spec)
        if cell and share < whole:
            steps = max(spec.al_rounds, int(spec.iterations * share / whole))
            sched = sched.replace(iterations=np.asarray(steps, np.asarray(sched.iterations).dtype))
        return sched.replace(evaluations=np.asarray(share, np.int32))

    def _served(self, call: Call, record: RunRecord) -> RunRecord:
        """The record with the warm-start rule's verdict (:func:`~jaxpallet.cell.serve.verdict`)
        and expected gap; a move served from outside the atlas's region is flagged so; a
        rejected move is queued for :meth:`improve` (when learning)."""
        record, decision = verdict(call, record, self.accept)
        if self.atlas is not None and not call.inside and decision.accepted:  # served, but from outside the region: flagged
            info = dataclasses.replace(record.search_info, served=OUTSIDE.verdict)
            record, decision = dataclasses.replace(record, search_info=info), OUTSIDE
        if not decision.accepted and self.learn:
            self.queue.put(Queued(call.task, call.plan.cell))
        return record

    def warm_starts(self, task: Task, count: int | None = None) -> tuple[list[np.ndarray], list[str], float] | None:
        """The atlas's warm starts for a move in its region (:meth:`Atlas.candidates`, up to
        ``count``; None: :attr:`count`): (decision vectors, where each comes from, the
        predicted minimum J); None without an atlas or outside its region."""
        if self.atlas is None or not self.atlas.covers(task):
            return None
        offered, predicted = self.atlas.candidates(task, count or self.count)
        return [c.z for c in offered], [c.source for c in offered], predicted

    def _problems(self, task: Task, boundary, cell: Cell | None) -> tuple[Problem, Problem]:
        """The coarse and report problems of a move (built once per duration and kind of
        cell, then retargeted: the same shapes, so the same compiled programs)."""
        key = (float(task.duration), cell is not None)
        with self._lock:
            if key not in self._templates:
                made = [
                    make_problem(self.robot, task, self.M, samples=n, limits=self.limits, boundary=boundary, cell=cell)
                    for n in (self.coarse, self.samples)
                ]
                self._templates[key] = (made[0], made[1])
            templates = self._templates[key]
        return tuple(retarget(p, self.robot, task, self.limits, boundary, cell) for p in templates)

    def candidates(self, task: Task, problem: Problem, cell: Cell | None = None) -> tuple[np.ndarray, list[str], float | None, bool]:
        """A call's candidates (:attr:`count` of them, (count, dim)), where each comes from,
        the predicted minimum (J; None without an atlas) and whether the move lies in the
        atlas's region: the learnt moves nearest to it, the atlas's, then the polynomial
        paths (:data:`LAWS`), the list padded with its first entry. The prediction is the
        atlas's, or for a move learnt before with the same ``cell``, the energy its full
        search found."""
        starts, sources, predicted, inside = [], [], None, False
        x = coordinates(task)
        scale = (
            np.maximum(np.abs(x), 1.0)
            if self.atlas is None
            else np.where(self.atlas.spec.high > self.atlas.spec.low, self.atlas.spec.high - self.atlas.spec.low, 1.0)
        )
        distance = lambda m: float(np.sum(((m.x - x) / scale) ** 2)) / len(x)
        near = [m for m in sorted(self.learned, key=distance)[:2] if distance(m) <= 0.05**2]
        for m in near:
            starts.append(m.z)
            sources.append("a move learnt before")
        if self.atlas is not None:
            offered, predicted = self.atlas.candidates(task, self.count)
            inside = self.atlas.covers(task)
            for c in offered[: max(0, self.count - len(LAWS) - len(starts))]:
                starts.append(c.z)
                sources.append(c.source)
        if near and distance(near[0]) <= 1e-12 and near[0].cell == cell:  # this very move, learnt: its full search's energy
            predicted = near[0].energy
        starts, sources = with_laws(problem, starts, sources, self.count)
        return starts, sources, predicted, inside

    # ------------------------------------------------------------------------- learning

    @property
    def pending(self) -> int:
        """Moves queued for :meth:`improve`."""
        return self.queue.qsize()

    def improve(self, limit: int | None = None) -> list[Result]:
        """Plan queued moves by the full search (``limit`` of them; None: all) and learn
        them: a move planned again, or a neighbour, starts from the answer."""
        out = []
        while limit is None or len(out) < limit:
            try:
                move = self.queue.get_nowait()
            except queue.Empty:
                break
            out.append(self.learn_move(move))
        return out

    def learn_move(self, move: Task | Queued) -> Result:
        """Plan one move (a queued one: clear of its cell) by the full search and learn it."""
        task, cell = (move.task, move.cell) if isinstance(move, Queued) else (move, None)
        r = optimize(self.robot, task, M=self.M, search=self.search, limits=self.limits, samples=self.samples, name=task.name, cell=cell)
        if r.feasible:
            with self._lock:
                self.learned.append(Learned(coordinates(task), np.asarray(r.z), r.total, cell))
        return r

    def _improve_forever(self) -> None:
        while True:
            move = self.queue.get()
            if move is _STOP:
                return
            self.learn_move(move)

    def close(self, timeout: float | None = None) -> None:
        """Stop the background worker (``background=True``): it finishes the move it is
        planning, if any, and exits; moves still queued stay queued (:meth:`improve` plans
        them). Waits up to ``timeout`` seconds (None: until it has stopped). Also lets the
        threads a call refines its candidates on go (a later call starts them anew).
        Idempotent."""
        with self._lock:
            pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=False)
        worker, self._worker = self._worker, None
        if worker is None:
            return
        pending = []
        while True:  # the stop goes first, ahead of the moves already queued
            try:
                pending.append(self.queue.get_nowait())
            except queue.Empty:
                break
        self.queue.put(_STOP)
        worker.join(timeout)
        for task in pending:
            self.queue.put(task)

    def __enter__(self) -> Planner:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


__all__ = ["LAWS", "Decision", "Learned", "PlanTiming", "Planner", "Queued"]
