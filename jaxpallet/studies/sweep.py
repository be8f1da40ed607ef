"""The sweep over the truncation order M (the paper's Figure 18): fast, monotone, resumable.

Each order M ∈ {start, start + step, …, stop} is optimised in turn (with
``sweep.thin_above``, above that order only every ``thin_spacing`` x M and the anchors; the
orders between take the answer of the searched order below, embedded exactly). With warm starts the
optimum of the previous order embeds exactly into M's decision space
(:func:`jaxpallet.motion.fourier.embed`) and is the start of M's search; since the family of M
contains that of M − 1, the best energy can only fall with M, and the sweep makes sure
the curve it reports does: every order's result is the better, on one common report grid,
of its own search and the embedded previous optimum.

Speed: orders are grouped in buckets (``sweep.buckets``); all orders of a bucket share one
compiled search, refinement and report program (their arrays are padded to the bucket's
size, the unused values masked), so 598 orders mean one compilation per bucket, not 598.
The evolutionary stage runs only up to ``sweep.evolution_max_order`` (where its global
exploration pays); above it a warm-started gradient refinement does the work. The chain
is one order after another, and a refinement runs on one core, so what needs nothing the
chain is about to find runs beside it on a machine of more than one core (:class:`_Side`):
the searches from the polynomial path (the anchors' best preset, the deep searches) ahead
of the chain, and an order's own searches side by side; each is the same computation from
the same inputs, so the records are those of the sweep that runs them in turn.

Robustness: each finished order is appended to ``<output>/sweep.jsonl`` as one line (its
energies, jerk, constraint error, times, and its decision vector), written with a single
``write`` and ``fsync``; a rerun into the same output folder skips the finished orders and
continues the chain from the last one, so an interrupt loses at most the order in flight.
A torn last line (a kill mid-write) is dropped on resume.

The same per-order records come from a Hydra multirun, one process per order
(``job=sweep_point``, see the README); ``job=sweep_report`` gathers any of them into one
table and Figure 18 (:mod:`jaxpallet.report.sweep`).
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import functools
import itertools
import time
from collections.abc import Callable, Sequence
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet.errors import ConfigError
from jaxpallet.io.stores import SweepStore, fingerprint, result_fingerprint
from jaxpallet.model.drive import PAPER, EnergySpec
from jaxpallet.model.limits import DEFAULT, NONE, LimitsSpec
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task, joint_boundary
from jaxpallet.motion.fourier import bucket_order, embed, make_family, n_free, samples_for_order, truncate
from jaxpallet.plan.answer import Candidate, answer_key, checked_each
from jaxpallet.plan.best_known import problem_key, propose, read_table, with_gap
from jaxpallet.plan.execute import start_point
from jaxpallet.plan.runs import RunPlan, run_plan
from jaxpallet.records import SearchInfo, SweepRecord, Timing
from jaxpallet.search.evolution import STRATEGIES, SearchSpec
from jaxpallet.search.layout import DEFAULT_LAYOUT, PopulationLayout
from jaxpallet.search.method import Searched, run_method
from jaxpallet.search.objective import fitness_and_energy
from jaxpallet.search.problem import Problem, make_problem
from jaxpallet.search.programs import in_parallel, workers
from jaxpallet.search.refine import RefineSpec
from jaxpallet.spec import Choice, Flag, Maybe, Nested, Real, Whole, Wholes, field, invalid, settings

RESULTS_FILE = "sweep.jsonl"


@dataclasses.dataclass(frozen=True)
class SweepSpec:
    """How to sweep M (``configs/sweep/*.yaml``).

    Attributes:
      start, stop, step: the orders M swept.
      warm_start: start M from the optimum of the previous order (exact embedding).
      buckets: orders padded to the smallest listed bucket >= M share compiled programs.
      evolution_max_order: the evolutionary stage runs up to this order; above, only the
        refinement (None: at every order). For a gradient-only search, its full schedule
        runs up to this order and ``warm_refine`` above it.
      evolution_restarts: seeds of the evolutionary stage per order (the best is kept).
      cold_restart: up to ``evolution_max_order``, also search each warm-started order
        from the polynomial start, and keep the better (low orders have several optima).
      cold_strategy: with ``cold_restart``, also run this evolutionary strategy (one of
        :data:`~jaxpallet.search.evolution.STRATEGIES`, ``evolution_restarts`` seeds, then
        the search's refinement) from the polynomial start, at every order up to
        ``evolution_max_order`` (None: not). With the gradient preset, ``auto_cma`` finds the
        basin that a gradient from the 3-4-5 path misses at M = 4.
      warm_refine: the refinement of warm-started orders (None: the search's own).
      anchors: orders at which the sweep searches harder (the orders the best-known table
        holds): the warm start is refined by ``anchor_refine`` instead of ``warm_refine``,
        and up to ``anchor_max_order`` ``anchor_search`` also runs from the polynomial
        path; the better answer is kept (None: no anchors).
      anchor_search, anchor_refine, anchor_max_order: as above (``anchor_search`` None: the
        sweep's search).
      anchor_base: above ``anchor_max_order``, an anchor's ``anchor_refine`` also runs from
        the answer of this order (embedded exactly; the lowest finished order at or above
        it), beside the one from the order below: a long continuation from a
        middle order's answer reaches lower at a high order than one from the chain's
        (the best preset's ``from_order_40`` is built on the same finding; None: not).
      deep_anchors, deep_search: orders at which ``deep_search`` also runs from the
        polynomial path (None: none): a continuation whose stages run to convergence
        (thousands of L-BFGS steps a width). In the middle orders where a continuation ends
        depends on how far each stage converges: from the 3-4-5 path at M = 20 under the
        limits, 12 stages of 1500 steps end at 822.0 J and of 6000 at 815.7 J (the table
        held 816.7), at M = 25 816.7 against 813.1 J. It costs about a minute an order, so
        it runs at a few orders, and the pass down and the carry up take its answers to the
        orders between.
      evolution_anchors, evolution_search, evolution_anchor_restarts: orders at which
        ``evolution_search`` (an evolutionary search, ``evolution_anchor_restarts`` seeds,
        None: ``evolution_restarts``, then its refinement) also runs from the polynomial
        path on the order's own grid (None: none). At M = 10 the lowest basin known is a
        CMA-ES one that no continuation from the 3-4-5 path reaches: the ``cma_long``
        preset reaches it on the sweep's 1000 samples with seeds 0 and 1 alike, not on the
        best preset's 300 (there it ends 0.42% higher).
      anchor_polish, polish_max_order: after the pass down and the carry up, every anchor's
        answer up to ``polish_max_order`` is refined once more by ``anchor_polish`` (narrower
        widths than the searches end at) and kept where it ranks better on the report grid,
        then the carry up runs again (None: not; :func:`polish_order`). The searches'
        continuations end at width 0.01, where the smoothed model's minimum is 0.01-0.03%
        above the exact model's (limits off at M = 16, 20, 50, 64: 821.262 -> 821.081,
        815.879 -> 815.707, 805.694 -> 805.607, 804.002 -> 803.841 J with widths 0.01,
        0.003, 0.001; about a second an order).
      descend: after the chain, the pass down: from each anchor (and the top order) down to
        the anchor below (that one included), each order is refined from the answer of the order above it
        truncated to it (:func:`descend_order`), until ``descend_misses`` orders in a row
        gain nothing; an order's answer is replaced where that is better. Then every order
        whose answer is above the order below it carries that one up (:func:`fill_order`),
        so the curve is non-increasing by construction.
      descend_refine: the refinement of the pass down (None: ``warm_refine``, else the
        search's own).
      thin_above, thin_spacing: above ``thin_above`` the chain and the pass down visit an
        order only when it is at least ``thin_spacing`` (a fraction of M) above the last
        one visited, or an anchor, or the stop (:meth:`visited`); every order between
        takes the answer of the visited order below it, embedded exactly (``carried from
        M = k``). Where the curve falls by a few thousandths of a percent an order, as
        above M = 128, a visited order every 2.5% of M leaves steps of at most a few
        hundredths of a percent and costs a tenth of visiting every order (None: every
        order is visited).
      samples_per_harmonic, min_samples: the optimisation grid, max(min_samples,
        samples_per_harmonic x bucket) samples.
      report_samples: the common report grid of every order (None: that of the stop).
    """

    SETTING = "sweep setting"

    start: int = field(3, rule=Whole(min=3))
    stop: int = field(600, rule=Whole(min=1))
    step: int = field(1, rule=Whole(min=1))
    warm_start: bool = field(True, rule=Flag())
    buckets: tuple[int, ...] = field((8, 16, 32, 64, 128, 256, 400, 600), rule=Wholes(min=3))
    evolution_max_order: int | None = field(None, rule=Maybe(Whole(min=3)))
    evolution_restarts: int = field(1, rule=Whole(min=1))
    cold_restart: bool = field(False, rule=Flag())
    cold_strategy: str | None = field(None, rule=Maybe(Choice(STRATEGIES)))
    warm_refine: RefineSpec | None = field(None, rule=Maybe(Nested(RefineSpec)))
    anchors: tuple[int, ...] | None = field(None, rule=Maybe(Wholes(min=3)), added="0.2.0")
    anchor_search: SearchSpec | None = field(None, rule=Maybe(Nested(SearchSpec)), added="0.2.0")
    anchor_refine: RefineSpec | None = field(None, rule=Maybe(Nested(RefineSpec)), added="0.2.0")
    anchor_max_order: int = field(52, rule=Whole(min=3), added="0.2.0")
    anchor_base: int | None = field(None, rule=Maybe(Whole(min=3)), added="0.4.0")
    deep_anchors: tuple[int, ...] | None = field(None, rule=Maybe(Wholes(min=3)), added="0.5.0")
    deep_search: SearchSpec | None = field(None, rule=Maybe(Nested(SearchSpec)), added="0.5.0")
    evolution_anchors: tuple[int, ...] | None = field(None, rule=Maybe(Wholes(min=3)), added="0.6.0")
    evolution_search: SearchSpec | None = field(None, rule=Maybe(Nested(SearchSpec)), added="0.6.0")
    evolution_anchor_restarts: int | None = field(None, rule=Maybe(Whole(min=1)), added="0.7.0")
    anchor_polish: RefineSpec | None = field(None, rule=Maybe(Nested(RefineSpec)), added="0.8.0")
    polish_max_order: int = field(64, rule=Whole(min=3), added="0.8.0")
    descend: bool = field(False, rule=Flag(), added="0.3.0")
    descend_misses: int = field(2, rule=Whole(min=1), added="0.3.0")
    descend_refine: RefineSpec | None = field(None, rule=Maybe(Nested(RefineSpec)), added="0.3.0")
    thin_above: int | None = field(None, rule=Maybe(Whole(min=3)), added="0.4.0")
    thin_spacing: float = field(0.025, rule=Real(above=0.0), added="0.4.0")
    samples_per_harmonic: int = field(8, rule=Whole(min=1))
    min_samples: int = field(1000, rule=Whole(min=1))
    report_samples: int | None = field(None, rule=Maybe(Whole(min=1)))

    def check(self, prefix: str) -> None:
        """Rules between fields (``spec.from_config`` calls this last)."""
        if self.stop < self.start:
            raise invalid(prefix, self, "stop", f"must be >= {prefix}.start = {self.start}")
        if max(self.buckets) < self.stop:
            raise invalid(prefix, self, "buckets", f"must include an order >= {prefix}.stop = {self.stop}")
        if self.report_samples is not None and self.report_samples < self.samples_for(self.stop):
            raise invalid(
                prefix, self, "report_samples", f"must be >= {self.samples_for(self.stop)}, the sample count of the largest order"
            )

    def orders(self) -> list[int]:
        return list(range(self.start, self.stop + 1, self.step))

    def visited(self) -> list[int]:
        """The orders the chain and the pass down search: every order up to ``thin_above``,
        the anchors and the stop, and between them those at least ``thin_spacing`` x M above
        the last visited one (and not within half that below an anchor); the others take
        the visited order below's answer."""
        orders = self.orders()
        if self.thin_above is None:
            return orders
        fixed = [M for M in orders if M <= self.thin_above or M in set(self.anchors or ()) or M in (orders[0], orders[-1])]
        out = []
        for M in orders:
            following = min((f for f in fixed if f > M), default=None)
            spaced = out and M >= out[-1] * (1.0 + self.thin_spacing)
            room = following is None or M * (1.0 + self.thin_spacing / 2) <= following  # (not just below a fixed order)
            if M in fixed or (spaced and room):
                out.append(M)
        return out

    def bucket(self, M: int) -> int:
        return bucket_order(M, self.buckets)

    def samples_for(self, M: int) -> int:
        """Optimisation grid of M: the sample count of its bucket."""
        return samples_for_order(bucket_order(M, self.buckets), base=self.min_samples, per_harmonic=self.samples_per_harmonic)

    @property
    def common_samples(self) -> int:
        """The report grid, one for every order (so embedded optima compare exactly)."""
        return self.report_samples or self.samples_for(self.stop)


def sweep_fingerprint(
    robot: Robot,
    task: Task,
    search: SearchSpec,
    sweep: SweepSpec,
    seed: int,
    limits: LimitsSpec,
    energy: EnergySpec = PAPER,
    *,
    versioned: bool = True,
) -> str:
    """What determines every order's result (the range aside, so a sweep can be extended):
    a :func:`~jaxpallet.io.stores.result_fingerprint`, JAX's version with the settings
    (``versioned=False``: without it, the fingerprint sweeps had before this policy)."""
    spec = {k: v for k, v in settings(sweep).items() if k not in ("start", "stop", "step")}
    for key, unset in (("cold_restart", False), ("cold_strategy", None)):
        if spec[key] == unset:  # (so that sweeps from before the setting keep their fingerprint)
            del spec[key]
    content = {"search": settings(search), "sweep": spec, "seed": seed, "limits": dataclasses.asdict(limits)}
    if energy != PAPER:  # (so that sweeps from before drive accounting keep their fingerprint)
        content["energy"] = dataclasses.asdict(energy)
    return (result_fingerprint if versioned else fingerprint)(content, (robot, task))


def sweep_store(
    path, robot: Robot, task: Task, search: SearchSpec, sweep: SweepSpec, seed: int, limits: LimitsSpec, energy: EnergySpec
) -> SweepStore:
    """The store of a sweep's records at ``path`` under its fingerprint (a file written
    before this policy, under the unversioned one, resumes)."""
    fp = lambda versioned: sweep_fingerprint(robot, task, search, sweep, seed, limits, energy, versioned=versioned)
    return SweepStore(path, fp(True), legacy=fp(False))


# ----------------------------------------------------------------------------- one order


def method_for(search: SearchSpec, sweep: SweepSpec, M: int, warm: bool) -> SearchSpec:
    """The search of order M: the preset, or only its refinement above
    ``evolution_max_order`` (warm-started orders refine with ``warm_refine`` if given)."""
    cap = sweep.evolution_max_order
    if cap is None or M <= cap or not search.evolutionary:
        # a gradient-only search runs its full schedule up to the cap, warm_refine above it
        if warm and not search.evolutionary and sweep.warm_refine is not None and (cap is None or M > cap):
            return dataclasses.replace(search, refine=sweep.warm_refine)
        return search
    refine = (sweep.warm_refine if warm else None) or search.refine
    if refine is None:
        raise ConfigError(f"sweep.evolution_max_order = {cap}: above it search.refine or sweep.warm_refine must say how to refine")
    return dataclasses.replace(search, strategy="none", refine=refine)


def _warm_start(problem: Problem, task: Task, previous: tuple[int, np.ndarray] | None, limits: LimitsSpec) -> jax.Array | None:
    """Another order's answer as a decision vector of this order's bucket (:func:`_carried`)."""
    return _carried(problem.family, task, problem.q0, problem.qf, previous, limits)


def _carried(family, task: Task, q0, qf, previous: tuple[int, np.ndarray] | None, limits: LimitsSpec) -> jax.Array | None:
    """Another order's answer as a decision vector of ``family`` (flat): a lower order's
    embedded exactly (one compiled embedding per bucket: the smaller family is padded to
    the same bucket), a higher order's truncated to this family by the least-squares fit
    of its motion on [0, T] (:func:`~jaxpallet.motion.fourier.truncate`; the pass down,
    :func:`descend_order`)."""
    if previous is None:
        return None
    M_prev, z_prev = previous
    bucket = max(family.bucket, M_prev)
    other = make_family(M_prev, float(task.duration), bucket=bucket, scale_power=family.scale_power, zero_jerk=limits.zero_jerk)
    z_prev = jnp.asarray(np.pad(np.asarray(z_prev), ((0, 0), (0, other.dim_per_joint - np.shape(z_prev)[1]))))
    carry = truncate if M_prev > int(family.order) else embed
    return carry(other, family, z_prev, jnp.asarray(q0)[:3], jnp.asarray(qf)[:3]).reshape(-1)


WARM, COLD, BASE = "warm", "cold", "base"
"""Where an order's search starts (:func:`_searches`): the order below's answer embedded
exactly, the polynomial path (3-4-5, as :func:`~jaxpallet.plan.execute.start_point` picks
it), the base order's answer (``anchor_base``)."""


class Plan(NamedTuple):
    """One search of an order: where it starts (:data:`WARM`, :data:`COLD`, :data:`BASE`),
    the search, and how many seeds it runs with (an evolutionary search: each seed a run of
    its own, the best kept; a gradient search: 1)."""

    start: str
    how: SearchSpec
    seeds: int = 1


def _searches(search: SearchSpec, sweep: SweepSpec, M: int, warm: bool, base: bool = False) -> list[Plan]:
    """The plans of an order, in the order they rank among equals: from the warm start
    (else the polynomial path), at an anchor up to ``anchor_max_order`` also
    ``anchor_search`` from the polynomial path and above it ``anchor_refine`` from ``base``
    (``anchor_base``'s answer), at a deep anchor also ``deep_search`` and at an evolution
    anchor ``evolution_search`` (``evolution_anchor_restarts`` seeds) from the polynomial
    path, and up to ``evolution_max_order`` with ``cold_restart`` also from the polynomial
    path, by the same search and by ``cold_strategy``; an evolutionary search runs
    ``evolution_restarts`` seeds unless said otherwise. ``warm``, ``base``: whether the
    order has that start. A plan that starts from the polynomial path (:data:`COLD`)
    depends on nothing another order finds, so a sweep runs it ahead (:class:`_Side`)."""
    method = method_for(search, sweep, M, warm)
    anchor = M in (sweep.anchors or ())
    if anchor and warm and sweep.anchor_refine is not None:
        method = dataclasses.replace(method, strategy="none", refine=sweep.anchor_refine, portfolio=None)
    plan = lambda start, how, seeds=None: Plan(start, how, (seeds or sweep.evolution_restarts) if how.evolutionary else 1)
    plans = [plan(WARM if warm else COLD, method)]
    if anchor and M <= sweep.anchor_max_order and warm:
        plans.append(plan(COLD, sweep.anchor_search or search))
    if anchor and M > sweep.anchor_max_order and warm and base:
        plans.append(plan(BASE, method))
    if M in (sweep.deep_anchors or ()) and sweep.deep_search is not None:
        plans.append(plan(COLD, sweep.deep_search))
    if M in (sweep.evolution_anchors or ()) and sweep.evolution_search is not None:
        plans.append(plan(COLD, sweep.evolution_search, sweep.evolution_anchor_restarts))
    cap = sweep.evolution_max_order
    if sweep.cold_restart and (cap is None or M <= cap):
        if warm:
            plans.append(plan(COLD, method))
        if sweep.cold_strategy is not None:
            plans.append(plan(COLD, dataclasses.replace(method, strategy=sweep.cold_strategy)))
    return plans


@dataclasses.dataclass(frozen=True)
class _Run:
    """One search of an order: its score (the fitness on the report grid), what it found,
    the search and where it started."""

    score: float
    found: Searched
    how: SearchSpec
    start: str


def _run_plans(
    problem: Problem, report: Problem, plans: list[Plan], starts: dict[str, jax.Array], seed: int, label: str,
    layout: PopulationLayout, side_by_side: bool = False,
) -> list[_Run]:  # fmt: skip
    """Every search of ``plans`` from its start, once per seed of its plan (seed r: the
    search's seed + 1000 r), in order (``side_by_side``: on the machine's cores at once,
    :func:`~jaxpallet.search.programs.in_parallel`; the same runs)."""

    def one(start: str, how: SearchSpec, r: int) -> _Run:
        found = run_method(how.quiet(), problem, starts[start], seed + 1000 * r, label=label, layout=layout)
        score = float(fitness_and_energy(report, jnp.asarray(found.z))[0])  # on the report grid, one program per bucket
        return _Run(score, found, how, start)

    calls = [functools.partial(one, p.start, p.how, r) for p in plans for r in range(p.seeds)]
    return in_parallel(calls) if side_by_side else [call() for call in calls]


def _cold_start(robot: Robot, task: Task, problem: Problem, search: SearchSpec) -> jax.Array:
    return start_point(robot, task, problem, search).z


@dataclasses.dataclass(frozen=True)
class _Found:
    """What an order's searches found: the best (with the evaluations and times of all of
    them), the search that found it, how many ran, and whether it started from the warm
    start (the order below's answer) or from the base order's."""

    searched: Searched
    won: SearchSpec
    runs: int
    from_warm: bool
    from_base: bool = False


def _best_search(runs: list[_Run]) -> _Found:
    """The best of an order's searches by fitness on the report grid (the first among
    equals), with the evaluations and times of all of them."""
    best = min(range(len(runs)), key=lambda i: (runs[i].score, i))
    won = runs[best]
    timing = functools.reduce(lambda a, b: a + b, (run.found.time for run in runs))
    info = dataclasses.replace(won.found.info, evaluations=sum(run.found.info.evaluations for run in runs))
    return _Found(Searched(won.found.z, info, timing), won.how, len(runs), won.start == WARM, won.start == BASE)


SIDE_WORKERS = 2
"""Threads of a sweep's side lane (:class:`_Side`)."""


class _Side:
    """The sweep's side lane: the searches of the orders to come that start from the
    polynomial path (:data:`COLD`: the anchors' best preset, the deep searches, the cold
    restarts), run in :data:`SIDE_WORKERS` threads beside the chain, queued in the chain's
    order when it starts; :meth:`runs` waits for an order's. They need nothing another
    order finds, so while the chain refines one order from the one below on one core, the
    cold searches of the orders to come run on the other. Each is the same search, from the
    same start, as in the chain's turn, so the sweep's answers, and its records, are the same
    either way (only the time differs). ``enabled=False`` (one core, or
    ``look_ahead=False``): no lane, everything runs in the chain's turn."""

    def __init__(self, run: SweepRun, todo: Sequence[int], warm: Callable[[int], bool], enabled: bool = True):
        self._run = run
        self.parallel = enabled  # (and an order's own searches run side by side, :func:`sweep_order`)
        pool = concurrent.futures.ThreadPoolExecutor
        self._pool = pool(max_workers=SIDE_WORKERS, thread_name_prefix="jaxpallet-side") if enabled else None
        self._cold: dict[int, concurrent.futures.Future] = {}
        for M in todo if enabled else ():
            cold = [p for p in _searches(run.search, run.sweep, M, warm(M)) if p.start == COLD]
            if cold:
                self._cold[M] = self._pool.submit(self._search, M, cold)

    def _search(self, M: int, plans: list[Plan]) -> list[_Run]:
        r = self._run
        problem, report = r.problems(M)
        starts = {COLD: _cold_start(r.robot, r.task, problem, r.search)}
        return _run_plans(problem, report, plans, starts, r.seed, f"M = {M} (ahead)", r.layout)

    def runs(self, M: int) -> list[_Run] | None:
        """Order M's cold searches run ahead (None: none were, or the lane is off)."""
        future = self._cold.pop(M, None)
        return None if future is None else future.result()

    def close(self) -> None:
        """Cancel what has not started, wait for what has."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)


def _order_problems(robot: Robot, task: Task, sweep: SweepSpec, M: int, limits: LimitsSpec, energy: EnergySpec) -> tuple[Problem, Problem]:
    """Order M's problem on its search grid (its bucket's) and on the common report grid."""
    settings = {"bucket": sweep.bucket(M), "limits": limits, "energy": energy}
    problem = make_problem(robot, task, M, samples=sweep.samples_for(M), **settings)
    report = make_problem(
        robot, task, M, samples=sweep.common_samples, synthesis=problem.synthesis, boundary=(problem.q0, problem.qf), **settings
    )
    return problem, report


def _order_record(
    robot: Robot,
    task: Task,
    search: SearchSpec,
    M: int,
    seed: int,
    problems: tuple[Problem, Problem],
    found: _Found,
    candidates: list[Candidate],
    reached: Callable[[str], str],
    limits: LimitsSpec,
    energy: EnergySpec,
    **fields,
) -> SweepRecord:
    """Order M's record: each candidate decided as a run of its own decides it, the best
    kept (:func:`~jaxpallet.plan.answer.checked_each`: the dense check, a tightening of an
    answer outside the limits, as ``optimize`` at M would run them; in order of fitness on
    the report grid, the first listed first among equals, so that an answer the search did
    not improve is reported as what it started from), measured on the report grid, its gap;
    ``reached`` says, from the source of the answer, how the order was reached."""
    t_report = time.perf_counter()
    problem, report = problems
    scores = {c.source: tuple(float(x) for x in fitness_and_energy(report, jnp.asarray(c.z))) for c in candidates}
    ordered = sorted(candidates, key=lambda c: scores[c.source][0])  # one program per bucket
    plan = _plan(M, problem.grid.size, problem.synthesis, seed, limits, energy, _tightening(found.won))
    answer = checked_each(plan, report, ordered, target=problem)
    searched = found.searched
    run = answer.record(plan, robot, task, report, answer.told(searched.info), searched.time + answer.time)
    run = with_gap(run, robot, task, plan, samples=report.grid.size)
    run = dataclasses.replace(run, search={"name": search.name}, samples=problem.grid.size, decision_dim=None, synthesis=None)
    run = dataclasses.replace(run, time=dataclasses.replace(run.time, report_s=time.perf_counter() - t_report))
    return SweepRecord(
        run=run,
        bucket=problem.family.bucket,
        report_samples=report.grid.size,
        restarts=found.runs,
        chosen=answer.source,
        search_energy=scores["search" if "search" in scores else candidates[0].source][1],
        z=np.asarray(answer.z).reshape(3, -1)[:, : n_free(M, limits.zero_jerk)],
        strategy=found.won.resolved_strategy(problem.free_dim),
        reached=reached(answer.source),
        **fields,
    )


TIGHTENING_STAGES = 2
"""A tightening of an order's answer (a bound broken between the search's samples) refines
at the last this many stages of the schedule that found it."""


def _tightening(search: SearchSpec) -> SearchSpec:
    """The search whose refinement a tightening of its answer runs: its schedule's narrow
    end (:data:`TIGHTENING_STAGES`). A tightening starts from the answer, just outside a
    bound: from the wide end of a long continuation (an anchor's, from width 5) it leaves
    the answer's basin (at M = 600 under the limits the anchor's 790.78 J, 0.37% over a
    reducer's torque on the dense grid, ended outside the limits and the warm start,
    792.33 J, stood; from the last two stages, 790.76 J within them)."""
    r = search.refine
    if r is None or r.stages <= TIGHTENING_STAGES:
        return search
    narrow = dataclasses.replace(r, sign_widths=r.sign_widths[-TIGHTENING_STAGES:], abs_widths=r.abs_widths[-TIGHTENING_STAGES:])
    return dataclasses.replace(search, refine=narrow)


def sweep_order(
    robot: Robot,
    task: Task,
    search: SearchSpec,
    sweep: SweepSpec,
    M: int,
    seed: int,
    previous: tuple[int, np.ndarray] | None,
    label: str = "",
    layout: PopulationLayout = DEFAULT_LAYOUT,
    limits: LimitsSpec = DEFAULT,
    energy: EnergySpec = PAPER,
    base: tuple[int, np.ndarray] | None = None,
    cold_runs: list[_Run] | None = None,
    side_by_side: bool = False,
) -> SweepRecord:
    """Optimise order M (from the previous order's optimum if given; at a high anchor also
    from ``base``, another lower order's, see ``SweepSpec.anchor_base``) under ``limits``
    and return its record (assessed on the common report grid, with its feasibility on the
    dense grid). ``cold_runs``: the order's searches from the polynomial path, already run
    (:class:`_Side`; None: run them here); ``side_by_side``: the searches run here run on
    the machine's cores at once (the same runs)."""
    t_start = time.perf_counter()
    problem, report = _order_problems(robot, task, sweep, M, limits, energy)
    warm, z_base = _warm_start(problem, task, previous, limits), _warm_start(problem, task, base, limits)
    plans = _searches(search, sweep, M, warm is not None, z_base is not None)
    ahead = cold_runs is not None
    here = [p for p in plans if not (ahead and p.start == COLD)]
    starts = {WARM: warm, BASE: z_base}
    if any(p.start == COLD for p in here):
        starts[COLD] = _cold_start(robot, task, problem, search)
    runs_here = iter(_run_plans(problem, report, here, starts, seed, label, layout, side_by_side=side_by_side))
    runs_ahead = iter(cold_runs or ())
    # every run in the plans' order (a plan: as many runs as its seeds), wherever it ran
    merged = [next(runs_ahead if ahead and p.start == COLD else runs_here) for p in plans for _ in range(p.seeds)]
    if next(runs_ahead, None) is not None:
        raise RuntimeError(f"M = {M}: the searches run ahead are not this order's")
    found = _best_search(merged)
    warm_candidate = [] if warm is None else [Candidate(np.asarray(warm), "warm_start")]
    candidates = [*warm_candidate, Candidate(np.asarray(found.searched.z), "search")]
    below = previous[0] if previous is not None else None
    refined = f"{REFINED} {base[0] if found.from_base else below}"
    how = lambda source: f"{CARRIED} {below}" if source == "warm_start" else (refined if found.from_warm or found.from_base else SEARCHED)
    record = _order_record(
        robot, task, search, M, seed, (problem, report), found, candidates, how, limits, energy,
        warm_start=warm is not None, sweep_warm_starts=sweep.warm_start, started_from=below if below is not None else "poly345",
    )  # fmt: skip
    return _timed(record, t_start)


def _timed(record: SweepRecord, t_start: float) -> SweepRecord:
    run = record.run
    return dataclasses.replace(
        record, run=dataclasses.replace(run, time=dataclasses.replace(run.time, wall_s=time.perf_counter() - t_start))
    )


SEARCHED, REFINED, CARRIED, TRUNCATED = "searched", "refined from M =", "carried from M =", "truncated from M ="
CARRIED_UP = "carried up from M ="
POLISHED = ", polished"
"""How an order was reached (a record's ``reached``): its own search from the polynomial
path (or by an evolutionary strategy) won; the order below's answer refined won; the order
below's answer, embedded exactly, was kept; the order above's answer truncated to this
order and refined (the pass down) beat what the order had; after the pass down, the order
below's answer, embedded exactly, was better (the carry up). :data:`POLISHED` follows any
of them where the polish (``sweep.anchor_polish``) lowered the order's answer."""


@dataclasses.dataclass(frozen=True)
class SweepRun:
    """What every order of one sweep shares: the robot and task, the search and the sweep's
    settings, the seed, the population layout, the limits and the accounting."""

    robot: Robot
    task: Task
    search: SearchSpec
    sweep: SweepSpec
    seed: int
    layout: PopulationLayout = DEFAULT_LAYOUT
    limits: LimitsSpec = DEFAULT
    energy: EnergySpec = PAPER

    def problems(self, M: int) -> tuple[Problem, Problem]:
        """Order M's problem on its search grid and on the report grid."""
        return _order_problems(self.robot, self.task, self.sweep, M, self.limits, self.energy)

    def record(self, M: int, problems, found: _Found, candidates, reached: str, started_from: int) -> SweepRecord:
        """Order M's record of a later pass (started from ``started_from``'s answer)."""
        r = self
        fields = {"warm_start": True, "sweep_warm_starts": r.sweep.warm_start, "started_from": started_from}
        how = lambda source: reached
        return _order_record(r.robot, r.task, r.search, M, r.seed, problems, found, candidates, how, r.limits, r.energy, **fields)


def _refined(
    run: SweepRun, M: int, current: SweepRecord, start: tuple[int, np.ndarray], refine: RefineSpec, reached: str, runs: int, label: str
) -> SweepRecord | None:
    """A later pass at order M: ``start`` (an order's answer, as a decision vector of M)
    refined by ``refine``, decided against M's ``current`` answer (kept first among equals)
    and, when ``start`` is another order's, the start itself; the new record of M
    (``reached``; ``runs``: the searches it counts) when that beats ``current``, else None."""
    t_start = time.perf_counter()
    problem, report = run.problems(M)
    z0 = _warm_start(problem, run.task, start, run.limits)
    kept = z0 if start[0] == M else _warm_start(problem, run.task, (M, current.z), run.limits)
    how = dataclasses.replace(run.search, strategy="none", refine=refine, portfolio=None).quiet()
    searched = run_method(how, problem, z0, run.seed, label=label, layout=run.layout)
    sources = ((kept, "kept"), (searched.z, "search")) + (() if start[0] == M else ((z0, "truncated"),))
    candidates = [Candidate(np.asarray(z), source) for z, source in sources]
    started_from = current.started_from if start[0] == M else start[0]
    record = run.record(M, (problem, report), _Found(searched, how, runs, False), candidates, reached, started_from)
    return None if record.chosen == "kept" else _timed(record, t_start)


def descend_order(run: SweepRun, M: int, above: SweepRecord, current: SweepRecord, label: str = "") -> SweepRecord | None:
    """The pass down at order M: the answer of the order above truncated to M (its
    coefficients cut at M and projected back onto M's rest-to-rest family, :func:`carried`)
    and refined by ``sweep.descend_refine``; the new record of M when that (or the
    truncation itself) beats M's ``current`` answer, else None."""
    refine = run.sweep.descend_refine or run.sweep.warm_refine or run.search.refine
    return _refined(run, M, current, (above.M, above.z), refine, f"{TRUNCATED} {above.M}", 1, label)


def polish_order(run: SweepRun, M: int, current: SweepRecord, label: str = "") -> SweepRecord | None:
    """The polish at order M (``sweep.anchor_polish``): M's answer refined once more at
    narrower widths than the searches end at, on the sweep's search grid; the new record of
    M (``reached``: the answer's own, then :data:`POLISHED`; the order's searches as its
    record counted them) when that beats the answer on the report grid (the dense check
    deciding, as for every record), else None."""
    reached = f"{current.reached}{POLISHED}"
    return _refined(run, M, current, (M, current.z), run.sweep.anchor_polish, reached, current.restarts, label)


def fill_order(run: SweepRun, M: int, below: SweepRecord, reached: str = CARRIED) -> SweepRecord:
    """Order M's record of the answer of an order below, embedded exactly: an order the chain
    did not visit (``sweep.thin_above``: ``carried from M = k``, k the visited order below)
    or the carry up (``reached`` :data:`CARRIED_UP`). The motion is that order's, so its
    measurements (energies on the report grid, jerk, the dense check) are that record's,
    not measured again; the decision vector is M's, its gap against M's entry of the table."""
    t_start = time.perf_counter()
    sweep, k = run.sweep, below.M
    family = make_family(M, float(run.task.duration), bucket=sweep.bucket(M), zero_jerk=run.limits.zero_jerk)
    z = _carried(family, run.task, *joint_boundary(run.robot, run.task), (k, below.z), run.limits)
    z = np.asarray(z).reshape(3, -1)[:, : n_free(M, run.limits.zero_jerk)]
    plan = _plan(M, below.run.samples, below.run.synthesis or "auto", run.seed, run.limits, run.energy)
    info = SearchInfo(
        strategy="none", stop=below.run.search_info.stop if below.run.search_info else SearchInfo().stop, started_from=f"M = {k}"
    )
    record = dataclasses.replace(below.run, name=f"M = {M}", M=M, gap=None, search_info=info, time=Timing())
    record = with_gap(record, run.robot, run.task, plan, samples=below.report_samples)
    out = dataclasses.replace(
        below, run=record, bucket=sweep.bucket(M), restarts=0, warm_start=True, started_from=k, chosen="warm_start", z=z,
        strategy="none", reached=f"{reached} {k}",
    )  # fmt: skip
    return _timed(out, t_start)


# ----------------------------------------------------------------------------- the chain


class _ETA:
    """Time left: seconds per unit of cost (samples × bucket size) as measured so far,
    separately for anchor orders, orders with an evolutionary stage and refinement-only
    orders."""

    def __init__(self, search: SearchSpec, sweep: SweepSpec, todo: Sequence[int]):
        anchors = set(sweep.anchors or ())
        self.kind = {M: "anchor" if M in anchors else method_for(search, sweep, M, warm=sweep.warm_start).evolutionary for M in todo}
        self.cost = {M: float(sweep.samples_for(M) * (sweep.bucket(M) + 8)) for M in todo}
        kinds = set(self.kind.values())
        self.left = {k: sum(c for M, c in self.cost.items() if self.kind[M] == k) for k in kinds}
        self.done = {k: [0.0, 0.0] for k in kinds}  # kind -> [cost, seconds]
        self.started = time.perf_counter()

    def update(self, M: int, seconds: float) -> tuple[float, float | None]:
        """(elapsed, seconds left, or None while a kind still to come has no measurement)."""
        k = self.kind[M]
        self.done[k][0] += self.cost[M]
        self.done[k][1] += seconds
        self.left[k] -= self.cost[M]
        left = 0.0
        for kind, cost_left in self.left.items():
            if cost_left <= 1e-9:
                continue
            cost, secs = self.done[kind]
            if cost == 0.0:
                return time.perf_counter() - self.started, None
            left += secs / cost * cost_left
        return time.perf_counter() - self.started, left


def _plan(
    M: int, samples: int, synthesis: str, seed: int, limits: LimitsSpec, energy: EnergySpec, search: SearchSpec | None = None
) -> RunPlan:
    """The run plan an order's answer is checked and recorded under (``search``: the one
    that found it, whose refinement a tightening runs)."""
    return run_plan(name=f"M = {M}", M=M, samples=samples, synthesis=synthesis, seed=seed, limits=limits, energy=energy, search=search)


def regap(records: list[SweepRecord], robot: Robot, task: Task, limits: LimitsSpec, energy: EnergySpec) -> list[SweepRecord]:
    """The records with their gaps against the best-known table as it is now (an entry
    added or lowered after an order ran changes that order's gap)."""
    out = []
    for r in records:
        plan = _plan(r.M, r.run.samples, r.run.synthesis or "auto", r.run.seed or 0, limits, energy)
        run = with_gap(dataclasses.replace(r.run, gap=None), robot, task, plan, samples=r.report_samples)
        out.append(dataclasses.replace(r, run=run))
    return out


def propose_records(records: list[SweepRecord], robot: Robot, task: Task, limits: LimitsSpec, energy: EnergySpec) -> list[int]:
    """Offer the answer of every order the best-known table holds (on the report grid; an
    answer counts when it is within the limits the sweep enforced) to lower its entry; the
    sweep adds no entries of its own, so that its gaps stay against independent searches.
    Returns the orders whose entry it lowered."""
    lowered, table = [], read_table()
    for r in records:
        if energy.minimised != "paper" or (not r.run.feasible and limits != NONE):
            continue
        if problem_key(robot, task, r.M, r.report_samples, limits) not in table:
            continue
        how = r.strategy if r.strategy not in (None, "", "none") else "no search"  # (a carried order's motion is another's)
        method = f"sweep ({r.run.search.get('name') if r.run.search else '?'}, {r.reached or r.strategy}, {how})"
        z = np.asarray(r.z).reshape(-1)
        try:
            if propose(robot, task, r.M, r.report_samples, limits, r.total, z, method):
                lowered.append(r.M)
        except OSError:  # an installed package's table may be read-only: nothing to lower there
            return lowered
    return lowered


def clock(s: float | None) -> str:
    """Seconds as ``m:ss`` (or ``h:mm:ss``); ``?`` for unknown."""
    if s is None:
        return "?"
    m, s = divmod(round(s), 60)
    return f"{m // 60}:{m % 60:02d}:{s:02d}" if m >= 60 else f"{m}:{s:02d}"


def run_chain(
    robot: Robot,
    task: Task,
    search: SearchSpec,
    sweep: SweepSpec,
    seed: int,
    store: SweepStore,
    energy_345: float,
    layout: PopulationLayout = DEFAULT_LAYOUT,
    say: Callable[[str], None] = print,
    limits: LimitsSpec = DEFAULT,
    energy: EnergySpec = PAPER,
    look_ahead: bool | None = None,
) -> list[SweepRecord]:
    """Optimise every order of the sweep not yet in ``store`` (each warm-started from the
    highest finished order below it, when ``sweep.warm_start``), appending each record as
    it finishes; then what follows the chain (:func:`_after_chain`: with ``sweep.descend``
    the pass down and the carry up, with ``sweep.anchor_polish`` the polish; each new record
    appended too: the file's last record of an order is the order's); returns the records
    of all orders of the range, in order.

    ``look_ahead``: the orders' searches from the polynomial path run in a side lane ahead
    of the chain, and an order's own searches side by side (:class:`_Side`; None: on a
    machine of more than one core); the answers and records are the same as without it,
    only sooner."""
    done = store.load()
    orders, visited = sweep.orders(), sweep.visited()
    todo = [M for M in visited if M not in done]
    thinned = f", {len(visited)} of them searched (above M = {sweep.thin_above} every {100 * sweep.thin_spacing:g}% of M)"
    say(
        f"jaxpallet sweep: M = {sweep.start}..{sweep.stop} step {sweep.step} ({len(orders)} orders"
        f"{thinned if len(visited) < len(orders) else ''}, {len([M for M in orders if M in done])} already done), "
        f"search {search.name}, warm starts {'on' if sweep.warm_start else 'off'}, "
        f"buckets {list(sweep.buckets)}, report grid {sweep.common_samples} samples; records in {store.path}"
    )
    eta = _ETA(search, sweep, todo)
    context = SweepRun(robot, task, search, sweep, seed, layout, limits, energy)

    keep = functools.partial(_keep, store, done, energy_345)
    first = min(done, default=None)
    warm = lambda M: sweep.warm_start and (M != todo[0] or (first is not None and first < M))
    side = _Side(context, todo, warm, enabled=workers() > 1 if look_ahead is None else look_ahead)
    try:
        for i, M in enumerate(todo, 1):
            previous = None
            if sweep.warm_start:
                lower = [k for k in done if k < M]
                if lower:
                    k = max(lower)
                    previous = (k, done[k].z)
            record = sweep_order(
                robot, task, search, sweep, M, seed, previous, label=f"M = {M}", layout=layout, limits=limits, energy=energy,
                base=_base(sweep, done, M), cold_runs=side.runs(M), side_by_side=side.parallel,
            )  # fmt: skip
            keep(record)
            elapsed, left = eta.update(M, record.run.time.wall_s)
            say(_line(f"[{i:3d}/{len(todo)}]", record, energy_345) + f"  elapsed {clock(elapsed)}  ETA {clock(left)}")
    finally:
        side.close()
    _after_chain(context, orders, set(visited), done, keep, say, energy_345)
    return [done[M] for M in orders]


def _after_chain(run: SweepRun, orders: list[int], visited: set[int], done: dict, keep: Callable, say: Callable, energy_345: float) -> None:
    """What follows the chain: the pass down (``sweep.descend``), the orders it did not
    visit filled, the carry up (with ``descend``), the polish (``sweep.anchor_polish``) and
    the carry up again."""
    sweep = run.sweep
    if sweep.descend:
        descend = lambda M, above, current: descend_order(run, M, above, current, label=f"M = {M} (down)")
        _pass_down(sweep, done, descend, keep, say, energy_345)
    _fill(orders, visited, done, functools.partial(fill_order, run), keep, say, energy_345)
    constrained = run.problems(orders[0])[0].constrained
    carry = functools.partial(fill_order, run, reached=CARRIED_UP)
    carry_up = lambda: _carry_up(orders, done, carry, keep, say, energy_345, constrained)
    if sweep.descend:
        carry_up()
    if sweep.anchor_polish is not None:  # (each anchor's answer as the carry up left it, then the carry up again)
        _polish(sweep, done, lambda M, current: polish_order(run, M, current, label=f"M = {M} (polish)"), keep, say, energy_345)
        carry_up()


def _keep(store: SweepStore, done: dict, energy_345: float, record: SweepRecord) -> None:
    """Append an order's record to the store and make it the order's answer in ``done``; a
    later pass's record of an order adds its time and evaluations to the order's."""
    if record.M in done:
        before, run = done[record.M].run, record.run
        timing = dataclasses.replace(run.time, wall_s=run.time.wall_s + before.time.wall_s)
        info = run.search_info and dataclasses.replace(
            run.search_info, evaluations=run.search_info.evaluations + before.search_info.evaluations
        )
        record = dataclasses.replace(record, run=dataclasses.replace(run, time=timing, search_info=info))
    record = dataclasses.replace(record, fingerprint=store.fingerprint, energy_345=energy_345)
    store.append(record)
    done[record.M] = record


def _base(sweep: SweepSpec, done: dict, M: int) -> tuple[int, np.ndarray] | None:
    """The base order's answer for anchor M (``sweep.anchor_base``: the lowest finished
    order at or above it, below M), or None."""
    if sweep.anchor_base is None or M <= sweep.anchor_max_order or M not in (sweep.anchors or ()):
        return None
    held = sorted(k for k in done if sweep.anchor_base <= k < M)
    if not held or held[0] == max(k for k in done if k < M):  # (the order below: its start is the warm one)
        return None
    return held[0], done[held[0]].z


def _line(head: str, record: SweepRecord, energy_345: float) -> str:
    """An order's line of the sweep's progress."""
    e = record.total
    return (
        f"{head} M = {record.M:3d}  E = {e:8.3f} J ({100 * (e / energy_345 - 1):+.1f}% vs 3-4-5)  "
        f"{'feasible' if record.run.feasible else 'INFEASIBLE'}  {record.run.time.wall_s:5.2f} s ({record.reached or record.chosen})"
    )


def _pass_down(sweep: SweepSpec, done: dict, descend: Callable, keep: Callable, say: Callable, energy_345: float) -> None:
    """The pass down (``sweep.descend``): from each anchor of the range, and its top order,
    down to the anchor below (itself included), each visited order (:meth:`SweepSpec.visited`)
    refined from the order above's answer truncated to it (:func:`descend_order`) until
    ``descend_misses`` orders in a row gain nothing. An order already reached so, or carried
    up after it (a resumed run), counts as a gain and is not redone.

    The walks run one after another, from the top anchor down: a walk often reaches its
    floor with a gain, and the walk below starts from that answer (run side by side from the
    chain's answers, 12 of the 32 walks of the default-limits sweep had to walk again, the
    costly ones of the high orders among them)."""
    orders = sweep.visited()
    tops = sorted({M for M in (sweep.anchors or ()) if M in done} | {orders[-1]}, reverse=True)
    for top in tops:
        floor = max([a for a in tops if a < top], default=orders[0])
        misses = 0
        walk = [M for M in orders if floor <= M <= top]  # (the anchor below too: its own walk starts from what it has then)
        for M, above in reversed(list(itertools.pairwise(walk))):
            if done[M].reached.startswith((TRUNCATED, CARRIED_UP)):
                misses = 0
                continue
            record = descend(M, done[above], done[M])
            if record is None:
                misses += 1
                if misses >= sweep.descend_misses:
                    break
                continue
            misses = 0
            keep(record)
            say(_line("[down]", record, energy_345))


def _polish(sweep: SweepSpec, done: dict, polish: Callable, keep: Callable, say: Callable, energy_345: float) -> None:
    """The polish (``sweep.anchor_polish``), after the pass down and the carry up: every
    anchor up to ``polish_max_order`` (its answer found there or carried from below)
    refined at narrower widths (:func:`polish_order`), kept where lower. It runs last so
    that the chain and the pass down are those of a sweep without it, and it can only lower
    an answer; a second carry up then takes a lowered anchor's answer up to the orders above
    it that it beats. An order polished before (a resumed run) is not redone."""
    for M in sorted(m for m in (sweep.anchors or ()) if m <= sweep.polish_max_order and m in done):
        current = done[M]
        if current.reached.endswith(POLISHED):
            continue
        record = polish(M, current)
        if record is not None:
            keep(record)
            say(_line("[polish]", record, energy_345))


def _fill(orders: list[int], visited: set[int], done: dict, fill: Callable, keep: Callable, say: Callable, energy_345: float) -> None:
    """Every order the chain did not visit (``sweep.thin_above``) takes the answer of the
    highest visited order below it, embedded exactly (:func:`fill_order`)."""
    for M in orders:
        if M not in done:
            record = fill(M, done[max(k for k in visited if k < M)])
            keep(record)
            say(_line("[fill]", record, energy_345))


def _carry_up(
    orders: list[int], done: dict, carry: Callable, keep: Callable, say: Callable, energy_345: float, constrained: bool = True
) -> None:
    """Every order whose answer ranks below the order beneath it (``constrained``: within
    the limits first, then energy; else energy alone: :func:`~jaxpallet.plan.answer.answer_key`)
    takes that one's answer, embedded exactly (:func:`fill_order`): the curve is
    non-increasing by construction."""
    rank = lambda r: answer_key(constrained, r.run.feasible, r.total, r.total)  # (a record outside the limits: by its energy)
    for below, M in itertools.pairwise(orders):
        a, b = rank(done[below]), rank(done[M])
        if b[0] > a[0] or (b[0] == a[0] and b[1] > a[1] * (1.0 + 1e-12)):
            record = carry(M, done[below])
            keep(record)
            say(_line("[carry]", record, energy_345))
