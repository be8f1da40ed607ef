"""The online planner: a minimum-energy move in milliseconds, from an atlas of solved moves.

A palletizing cell decides each place pose as the case arrives, so the plan must come
while the robot is still moving. :class:`Planner` keeps its compiled programs; each
:meth:`Planner.plan` call

1. finds the move's joint angles (inverse kinematics) and checks its settings;
2. takes its warm starts from the atlas (:mod:`jaxpallet.plan.atlas`): the multilinear
   interpolation of the cell's corners and the nearest node;
3. refines the better of them with a short continuation on a coarse grid (one compiled
   program: the candidates' fitness, then L-BFGS on the smoothed energy), and assesses
   the answer on the report grid and against every limit on the dense grid (a second);
   an answer that breaks a limit is refined again under the augmented Lagrangian;
4. builds the same :class:`~jaxpallet.Result` as
   :func:`jaxpallet.optimize` (``.export()`` works);
5. falls back to the full search (:func:`jaxpallet.optimize` with the ``best`` preset) when
   the move is outside the atlas's region, when the answer breaks a limit, or when its
   energy is more than ``accept`` above the atlas's prediction; the result says which
   (``record.search_info.started_from``).

:attr:`Planner.last` holds the last call's time, stage by stage.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet.io.configs import load_preset
from jaxpallet.io.records import fingerprint
from jaxpallet.model.limits import check_peaks
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task, joint_boundary, task_from_config
from jaxpallet.motion.fourier import check_order, samples_for_order
from jaxpallet.plan.api import Result, optimize
from jaxpallet.plan.assess import fourier_measures, record_of
from jaxpallet.plan.atlas import Atlas, AtlasSpec, NodeStore, atlas_document, check_atlas, load_atlas, solve_nodes
from jaxpallet.plan.execute import execute_fourier
from jaxpallet.plan.runs import limits_spec, run_plan, search_spec
from jaxpallet.records import SearchInfo, StopReason, Timing
from jaxpallet.search.evolution import SearchSpec
from jaxpallet.search.problem import Problem, fitness, make_problem, retarget
from jaxpallet.search.programs import compiled
from jaxpallet.search.refine import RefineResult, RefineSpec, engine_settings, refine_program, schedule, trimmed
from jaxpallet.spec import from_config

ONLINE = RefineSpec(sign_widths=(0.05, 0.01), abs_widths=(0.05, 0.01), iterations=35, memory=30, tolerance=1e-9, al_rounds=3)
"""The online refinement: a short continuation at small smoothing widths (the atlas's start
is already near the minimum), on the coarse grid."""

BUILD = RefineSpec(
    sign_widths=(1.0, 0.3, 0.1, 0.03, 0.01),
    abs_widths=(1.0, 0.3, 0.1, 0.03, 0.01),
    iterations=600,
    memory=200,
    tolerance=1e-10,
    al_rounds=3,
)
"""How an atlas node warm-started from its neighbour is refined (on the report grid)."""


@dataclasses.dataclass(frozen=True)
class PlanTiming:
    """One :meth:`Planner.plan` call's seconds: checking the settings and inverse
    kinematics, the warm-start lookup, the refinement, the assessment and dense check, the
    record, the full search (0 unless it fell back) and the whole call."""

    setup_s: float = 0.0
    lookup_s: float = 0.0
    refine_s: float = 0.0
    check_s: float = 0.0
    record_s: float = 0.0
    fallback_s: float = 0.0
    total_s: float = 0.0


def online_program(optimizer: str, memory: int):
    """``(problem, candidates (k, dim), schedule) -> (refinement, fitness of each candidate)``:
    the best candidate by fitness, refined."""
    refine = refine_program(optimizer, memory)

    def run(problem: Problem, candidates: jax.Array, sched) -> tuple[RefineResult, jax.Array]:
        f = jax.vmap(lambda z: fitness(problem, z))(candidates)
        return refine(problem, candidates[jnp.argmin(f)], sched), f

    return run


def check_program(dense: int):
    """``(report problem, z) -> Measures`` on the report grid and the dense grid."""
    return lambda problem, z: fourier_measures(problem, z, dense=dense)


def record_feasible(planner: Planner, task: Task, boundary, measures, dense: int) -> bool:
    """Whether measured peaks are within the planner's limits (the dense check alone)."""
    q0, qf = boundary
    return check_peaks(planner.robot, planner.limits, q0, qf, float(task.duration), measures.peaks, dense + 2).feasible


class Planner:
    """Plans moves from an atlas in milliseconds (see the module docstring).

    Args:
      robot: the robot (``jaxpallet.load_robot()``).
      M: the Fourier law's order.
      limits: what the plans respect (None: the robot's speed and torque limits).
      atlas: an :class:`~jaxpallet.plan.atlas.Atlas`, the path of one, or None (every plan a
        full search).
      search: the full search's preset (when the atlas does not cover a move).
      refine: the online refinement (:data:`ONLINE`).
      samples: the report grid (None: max(1000, 8 M), as :func:`jaxpallet.optimize`).
      coarse: the refinement's grid (None: max(300, 4 M)).
      accept: the largest excess of a warm answer's energy over the atlas's prediction
        before the planner falls back to the full search (relative).
    """

    def __init__(
        self,
        robot: Robot,
        *,
        M: int = 8,
        limits: Any = None,
        atlas: Atlas | str | Path | None = None,
        search: str | Mapping | SearchSpec = "best",
        refine: RefineSpec = ONLINE,
        samples: int | None = None,
        coarse: int | None = None,
        accept: float = 0.005,
    ):
        self.robot, self.M, self.limits = robot, check_order(M), limits_spec(limits)
        self.atlas = load_atlas(atlas) if isinstance(atlas, str | Path) else atlas
        if self.atlas is not None:
            check_atlas(self.atlas, robot, self.limits, self.M)
        self.search, self.refine, self.accept = search_spec(search), refine, float(accept)
        self.samples = samples or samples_for_order(self.M)
        self.coarse = coarse or max(300, 4 * self.M)
        self.online_search = SearchSpec(name="online", strategy="none", refine=refine)
        self._templates: dict[float, tuple[Problem, Problem]] = {}
        self.last = PlanTiming()

    def _problems(self, task: Task, boundary) -> tuple[Problem, Problem]:
        """The coarse and report problems of a move (built once per duration, then
        retargeted: same shapes, so the same compiled programs)."""
        T = float(task.duration)
        if T not in self._templates:
            coarse = make_problem(self.robot, task, self.M, samples=self.coarse, limits=self.limits)
            report = make_problem(self.robot, task, self.M, samples=self.samples, limits=self.limits)
            self._templates[T] = (coarse, report)
        coarse, report = self._templates[T]
        return retarget(coarse, self.robot, task, self.limits, boundary), retarget(report, self.robot, task, self.limits, boundary)

    def warm_starts(self, task: Task) -> tuple[np.ndarray, float] | None:
        """(candidates (k, dim), predicted energy J) from the atlas: the interpolation of
        the move's cell and its nearest node; None when the move is not in the region."""
        if self.atlas is None or not self.atlas.covers(task):
            return None
        z, energy, nearest = self.atlas.interpolate(task)
        return np.stack([z, nearest]), energy

    def plan(self, start: Any, end: Any, *, payload: float = 0.0, duration: float = 3.0, name: str | None = None) -> Result:
        """The minimum-energy move from pose ``start`` to pose ``end`` ((X, Y, Z, Φ), m and
        rad) carrying ``payload`` kg in ``duration`` s, rest to rest: a
        :class:`~jaxpallet.Result` as :func:`jaxpallet.optimize` gives.

        Raises:
          ConfigError, UnreachablePoseError: a bad pose, payload or duration (one line).
        """
        t0 = time.perf_counter()
        task = task_from_config({"name": name or "online move", "start": start, "end": end, "duration": duration, "payload": payload})
        boundary = joint_boundary(self.robot, task)
        t1 = time.perf_counter()
        warm = self.warm_starts(task)
        t2 = time.perf_counter()
        timing = PlanTiming(setup_s=t1 - t0, lookup_s=t2 - t1)
        if warm is None:
            return self._full(task, "outside the atlas's region", timing, t0)
        return self._warm(task, boundary, warm, timing, t0)

    def refine_from(self, task: Task, boundary, candidates: np.ndarray) -> tuple[np.ndarray, SearchInfo, Any, float]:
        """The better candidate refined: first by the smoothed energy alone (the atlas's
        start is near a minimum within the limits), and only when that answer breaks a
        limit on the dense grid, again under the augmented Lagrangian. Returns the answer,
        what the search did, its :class:`~jaxpallet.plan.assess.Measures` and the seconds
        spent checking."""
        coarse, report = self._problems(task, boundary)
        dense = self.limits.dense_factor * self.samples
        check = compiled(check_program, (dense,), report, jnp.asarray(candidates[0]))
        evaluations, check_s, z, start = len(candidates), 0.0, jnp.asarray(candidates), None
        for problem in (coarse.replace(constrained=False), coarse):
            sched = schedule(self.refine)
            refine = compiled(online_program, engine_settings(self.refine), problem, jnp.asarray(z), sched)
            result, f = jax.device_get(refine(problem, jnp.asarray(z), sched))
            result = trimmed(result, self.refine)
            start = float(np.min(f)) if start is None else start
            evaluations += int(result.evaluations)
            t = time.perf_counter()
            measures = jax.device_get(check(report, jnp.asarray(result.best)))
            check_s += time.perf_counter() - t
            z = np.asarray(result.best)[None]
            if not problem.constrained and record_feasible(self, task, boundary, measures, dense):
                break
        stages = tuple(np.asarray(result.stage_energy).tolist())
        info = SearchInfo(evaluations=evaluations, stop=StopReason.REFINED, refine_stage_energy=stages, start_energy=start)
        return np.asarray(result.best), info, measures, check_s

    def _warm(self, task: Task, boundary, warm, timing: PlanTiming, t0: float) -> Result:
        candidates, predicted = warm
        t1 = time.perf_counter()
        z, info, measures, check_s = self.refine_from(task, boundary, candidates)
        t2 = time.perf_counter()
        plan = run_plan(M=self.M, search=self.online_search, limits=self.limits, samples=self.samples, name=task.name)
        info = dataclasses.replace(info, strategy="atlas + optax lbfgs", started_from="atlas")
        dense = self.limits.dense_factor * self.samples
        report = self._templates[float(task.duration)][1]
        record = record_of(
            plan, self.robot, task, measures, dense + 2, problem=report, info=info, time=Timing(run_s=t2 - t1), boundary=boundary
        )
        t3 = time.perf_counter()
        excess = record.total / predicted - 1.0
        if not record.feasible:
            return self._full(task, f"the warm answer breaks {record.limits.worst.describe()}", timing, t0)
        if excess > self.accept:
            return self._full(task, f"the warm answer is {100 * excess:.2f}% above the atlas's prediction", timing, t0)
        total = time.perf_counter() - t0
        self.last = dataclasses.replace(timing, refine_s=t2 - t1 - check_s, check_s=check_s, record_s=t3 - t2, total_s=total)
        record = dataclasses.replace(record, time=dataclasses.replace(record.time, wall_s=total))
        return Result(self.robot, task, plan, record, z)

    def _full(self, task: Task, reason: str, timing: PlanTiming, t0: float) -> Result:
        """The full search (:func:`jaxpallet.optimize`), its result saying why it ran."""
        t1 = time.perf_counter()
        result = optimize(self.robot, task, M=self.M, search=self.search, limits=self.limits, samples=self.samples, name=task.name)
        info = dataclasses.replace(
            result.record.search_info, started_from=f"{result.record.search_info.started_from}: full search ({reason})"
        )
        self.last = dataclasses.replace(timing, fallback_s=time.perf_counter() - t1, total_s=time.perf_counter() - t0)
        return dataclasses.replace(result, record=dataclasses.replace(result.record, search_info=info))

    def solve_node(self, task: Task, start: np.ndarray | None) -> tuple[float, bool, np.ndarray]:
        """An atlas node: the full search, and when ``start`` (the nearest node solved
        before) is given also :data:`BUILD`'s refinement from it on the report grid; the
        lower answer within the limits is kept (a neighbour's basin is not always the
        node's best, and the full search alone may land in another basin than its
        neighbours)."""
        full = optimize(self.robot, task, M=self.M, search=self.search, limits=self.limits, samples=self.samples)
        if start is None:
            return full.total, full.feasible, full.z
        warm = SearchSpec(name="atlas build", strategy="none", refine=BUILD)
        r = optimize_from(self.robot, task, self.M, warm, self.limits, self.samples, start)
        best = min((x for x in (full, r) if x.feasible), key=lambda x: x.total, default=full)
        return best.total, best.feasible, best.z


def optimize_from(robot: Robot, task: Task, M: int, search: SearchSpec, limits, samples: int, start: np.ndarray) -> Result:
    """:func:`jaxpallet.optimize`'s run from a given start (a warm start of the same family)."""
    plan = run_plan(M=M, search=search, limits=limits, samples=samples, name=task.name)
    record, z = execute_fourier(plan, robot, task, start=start, started_from="a neighbouring atlas node")
    return Result(robot, task, plan, record, z)


def build_atlas(
    robot: Robot,
    region: AtlasSpec | Mapping | None = None,
    *,
    limits: Any = None,
    search: str | Mapping | SearchSpec = "best",
    folder: str | Path | None = None,
    progress: Callable[[str], None] = lambda line: None,
) -> Atlas:
    """The atlas of a region (None: ``configs/atlas/default.yaml``, the default pallet's
    volume, payloads 0 to 120 kg): every node solved as :func:`jaxpallet.plan.atlas.solve_nodes`
    says, each by the full search and (after the first) by a refinement from its nearest
    solved neighbour, the lower kept (:meth:`Planner.solve_node`).
    ``folder``: keep each solved node there, so that an interrupted build resumes."""
    spec = (
        region
        if isinstance(region, AtlasSpec)
        else from_config(AtlasSpec, load_preset("atlas", "default") if region is None else region, "atlas")
    )
    planner = Planner(robot, M=spec.M, limits=limits, search=search)
    store = None
    if folder is not None:
        key = fingerprint(
            {"spec": atlas_document(spec), "limits": dataclasses.asdict(planner.limits), "search": dataclasses.asdict(planner.search)},
            robot,
        )
        store = NodeStore(Path(folder) / "nodes", key)
    return solve_nodes(robot, spec, limits=planner.limits, solve=planner.solve_node, store=store, progress=progress)
