"""What a run reports, as typed records: energies, drive accounting, jerk, feasibility,
the search's outcome, timing, and the run and sweep records that hold them.

Each layer fills the record of what it computes: the model its :class:`Energy`,
:class:`DriveEnergy` and :class:`Feasibility`, the motion layer the :class:`JerkSummary`,
a search its :class:`SearchInfo` (how it stopped is a :class:`StopReason`) and
:class:`Timing`; :func:`jaxpallet.plan.assess.assess` puts them together into one
:class:`RunRecord`, whoever asked (a single run, a sweep, a batch, a pallet, the online
planner). Records are frozen; a later fact (the reduction against a baseline, the gap to
the best-known energy) is added with :func:`dataclasses.replace`. Nothing here formats:
``jaxpallet.io.record_json`` writes records to JSON and reads them back (results.json,
sweep.jsonl, ``runs/``), the report layer lays them out as tables.

:class:`Energy` and :class:`DriveEnergy` are pytrees: the model returns them from compiled
code with array leaves; a record holds them with NumPy leaves.
"""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Mapping
from typing import Any

import jax
import numpy as np

from jaxpallet._pytree import pytree_dataclass


def field_added(version: str, default: Any = None) -> Any:
    """A record field that versions before ``version`` did not write (None when read from
    them)."""
    return dataclasses.field(default=default, metadata={"added": version})


FLAT = "<flat>"
"""The JSON key of a record field whose own keys sit in its parent's object."""


def json_field(key: str | None = None, *, legacy: Any = dataclasses.MISSING, **kwargs: Any) -> Any:
    """A record field as JSON holds it: under ``key`` (None: its name; :data:`FLAT`: its
    keys in the parent's object), and ``legacy``: its value when a file of an early version
    lacks it. ``kwargs`` are :func:`dataclasses.field`'s (``default``)."""
    metadata = {**({"json": key} if key else {}), **({"legacy": legacy} if legacy is not dataclasses.MISSING else {})}
    return dataclasses.field(metadata=metadata, **kwargs)


JOINT_NAMES = ("waist", "shoulder", "elbow")
"""The three joints that carry energy, in the order of every (..., 3) array."""

ENERGY_FIELDS = ("mechanical", "copper", "friction", "dissipation", "total", "useful")
"""The fields of :class:`Energy`, in the order of reports."""

DRIVE_FIELDS = ("paper", "shared_bus", "regenerative", "brake", "peak_bus")
"""The fields of :class:`DriveEnergy` that reports list."""

LIMITS = ("speed", "motor_torque", "rms_torque", "reducer_torque", "jerk")
"""Every rating a motion is checked against, in the order of reports."""

CELL_LIMITS = ("joint_range", "clearance")
"""The cell's limits a motion is checked against too: the joints' ranges (always) and the
clearance to the cell's obstacles (with a cell)."""


# ----------------------------------------------------------------------------- energies


@pytree_dataclass
class Energy:
    """Energy per joint over a motion, each (3,) in J (waist, shoulder, elbow), eq 54-58:
    mechanical W_E, copper loss, friction; dissipation = friction + copper (eq 56); total
    W_S = mechanical + copper (eq 54); useful = total − dissipation."""

    mechanical: jax.Array
    copper: jax.Array
    friction: jax.Array
    dissipation: jax.Array
    total: jax.Array
    useful: jax.Array

    @property
    def sum(self) -> dict[str, float]:
        """Each field summed over the joints, J."""
        return {k: float(np.sum(np.asarray(getattr(self, k)))) for k in ENERGY_FIELDS}


@pytree_dataclass
class DriveEnergy:
    """What one motion costs at the drives, J (scalars): the paper's accounting (every
    joint's |P|, eq 54), a shared DC bus, a regenerative supply of efficiency
    ``efficiency``; the brake-resistor energy, J, and the peak bus power, W
    (:mod:`jaxpallet.model.drive`)."""

    paper: jax.Array
    shared_bus: jax.Array
    regenerative: jax.Array
    brake: jax.Array
    peak_bus: jax.Array
    efficiency: jax.Array


@dataclasses.dataclass(frozen=True)
class JerkSummary:
    """Peak |jerk| and RMS jerk (√(∫ jerk² dt / T)) of joints 1-3, rad/s³, (3,) each."""

    peak: tuple[float, ...]
    rms: tuple[float, ...]


# ----------------------------------------------------------------------------- feasibility


@dataclasses.dataclass(frozen=True)
class LimitCheck:
    """One limit over a motion, per joint (waist, shoulder, elbow), or per entry of
    ``labels`` (the joints' ranges: θ1 … θ4; the clearance: the closest obstacle): the peak
    of the limited quantity, its bound (None: no bound) and their ratio (0 where there is
    no bound; feasible up to 1 + tolerance), the unit of peak and bound, and whether the
    search enforced it."""

    peak: tuple[float, ...]
    bound: tuple[float | None, ...]
    ratio: tuple[float, ...]
    unit: str
    enforced: bool
    labels: tuple[str, ...] | None = field_added("0.3.0")

    def label(self, i: int) -> str:
        """What entry i is: a joint (waist, shoulder, elbow), or this check's own label."""
        return self.labels[i] if self.labels else JOINT_NAMES[i]


@dataclasses.dataclass(frozen=True)
class WorstLimit:
    """The limit a motion comes closest to breaking (or breaks most): its name, joint and
    ratio of peak to bound (an empty name and 0 when nothing is bounded)."""

    limit: str
    joint: str
    ratio: float

    def describe(self) -> str:
        """``speed of the waist at 1.012 x its bound``."""
        return f"{self.limit} of the {self.joint} at {self.ratio:.4g} x its bound"


@dataclasses.dataclass(frozen=True)
class Feasibility:
    """A motion against the robot's limits, checked on a dense grid
    (:func:`jaxpallet.model.limits.check`).

    Attributes:
      limits: per limit (:data:`LIMITS`), its :class:`LimitCheck`.
      tolerance: a motion is feasible when every ratio is within 1 + tolerance.
      grid: the samples of the dense check.
      jerk_vs_345: peak jerk over the 3-4-5 law's on the same task, per joint (None for a
        joint that does not move).
      spec: the limits settings the run used (``LimitsSpec`` as plain data).
    """

    limits: Mapping[str, LimitCheck]
    tolerance: float
    grid: int
    jerk_vs_345: tuple[float | None, ...]
    spec: Mapping[str, Any]

    @property
    def worst(self) -> WorstLimit:
        """The largest ratio over every limit and joint."""
        worst = WorstLimit("", "", 0.0)
        for name in LIMITS + CELL_LIMITS:
            if name not in self.limits:
                continue
            check = self.limits[name]
            j = int(np.argmax(check.ratio))
            if check.ratio[j] > worst.ratio:
                worst = WorstLimit(name, check.label(j), float(check.ratio[j]))
        return worst

    @property
    def feasible(self) -> bool:
        """Whether the robot can run the motion: every ratio within 1 + tolerance."""
        return self.worst.ratio <= 1.0 + self.tolerance

    @property
    def reducer_ratio(self) -> float:
        """The largest reducer-torque ratio (peak over the allowable torque)."""
        return float(max(self.limits["reducer_torque"].ratio))

    def enforced(self, limit: str) -> bool:
        """Whether the search enforced ``limit``."""
        return bool(self.limits[limit].enforced)


# ----------------------------------------------------------------------------- search outcome


class StopReason(enum.Enum):
    """How a run's search ended (its value is the text results.json has always held)."""

    MAX_GENERATIONS = "max_generations"
    STALL = "stall"
    FITNESS_LIMIT = "fitness_limit"
    REFINED = "refined"
    EVALUATED = "evaluated"

    @property
    def message(self) -> str:
        return {
            StopReason.MAX_GENERATIONS: "the evolutionary stage ran all its generations",
            StopReason.STALL: "the best energy stalled for stall_generations",
            StopReason.FITNESS_LIMIT: "the best energy reached the fitness limit",
            StopReason.REFINED: "the gradient refinement ran its schedule",
            StopReason.EVALUATED: "nothing was searched: a given motion was evaluated",
        }[self]


class Fallback(enum.Enum):
    """What a run reports when its answer breaks a limit on the dense check (after the
    tightenings): nothing to say (the answer is within the limits, or no limit was
    enforced), the start (which is within them), the answer, flagged infeasible, or (the
    online planner, out of time) a polynomial path within the limits."""

    NONE = "none"
    START = "start"
    INFEASIBLE = "infeasible"
    POLYNOMIAL = "polynomial"


class Verdict(str, enum.Enum):
    """Why a warm answer stands or does not (the warm-start rule,
    :func:`jaxpallet.cell.warm.judge`); a ``str`` enum: its value is the text records have
    always stored (``"accepted"``), and it compares equal to it."""

    ACCEPTED = "accepted"
    NO_CANDIDATE = "no_candidate"
    OUTSIDE = "outside"
    BREAKS_LIMIT = "breaks_limit"
    ABOVE_PREDICTION = "above_prediction"

    def __str__(self) -> str:
        return self.value

    def __format__(self, spec: str) -> str:
        return format(self.value, spec)


@dataclasses.dataclass(frozen=True)
class Timing:
    """Seconds, and what was compiled.

    Attributes:
      compile_s: seconds XLA spent compiling programs for this run (JAX's own compile
        events, :mod:`jaxpallet._compiles`; programs loaded from the persistent cache are
        counted apart).
      run_s: seconds running compiled programs.
      wall_s: the whole run.
      report_s: (a sweep order) writing its report; batch_wall_s: (a batch) its share of
        the batch's wall time.
      programs: XLA programs compiled for this run (not found in the persistent cache).
      cache_hits: programs loaded from the persistent cache instead; cache_s: the seconds
        that took.
      trace_s: seconds tracing and lowering the run's functions (a jit's first call).
    """

    compile_s: float = 0.0
    run_s: float = 0.0
    wall_s: float = 0.0
    report_s: float | None = None
    batch_wall_s: float | None = None
    programs: int | None = field_added("0.3.0")
    cache_hits: int | None = field_added("0.3.0")
    cache_s: float | None = field_added("0.3.0")
    trace_s: float | None = field_added("0.3.0")

    def __add__(self, other: Timing) -> Timing:
        """Run times added (compiles are counted for a whole run, by its compile log)."""
        return dataclasses.replace(self, run_s=self.run_s + other.run_s)

    def shared(self, parts: int) -> Timing:
        """An equal share of a batch's run time."""
        return Timing(run_s=self.run_s / parts)

    def compiled(self, log) -> Timing:
        """This timing with the counts of a :class:`~jaxpallet._compiles.CompileLog`."""
        return dataclasses.replace(
            self, compile_s=log.compile_s, programs=log.programs, cache_hits=log.cache_hits, cache_s=log.cache_s, trace_s=log.trace_s
        )

    def describe(self) -> str:
        """``compiled 3 programs in 12.1 s (5 from the cache), run 4.2 s``, or the run time
        alone for a record that does not know its compiles."""
        if self.programs is None:
            return f"compile {self.compile_s:.1f} s, run {self.run_s:.1f} s"
        plural = "s" if self.programs != 1 else ""
        cached = f", {self.cache_hits} from the cache" if self.cache_hits else ""
        return f"compiled {self.programs} program{plural} in {self.compile_s:.1f} s{cached}, run {self.run_s:.1f} s"


@dataclasses.dataclass(frozen=True)
class SearchInfo:
    """What a search did: the strategy that ran (e.g. ``CMA_ES + optax lbfgs``), energy
    evaluations and generations used, invalid individuals (NaN or inf energy), how it
    stopped, the best energy per generation (None while nothing within the limits was
    found), the exact energy at the start and after each refinement stage (and the worst
    violation, under limits), the bounds tightened after the dense check, what was
    reported when the answer broke a limit, the start's energy and where it started,
    (a portfolio search) the member whose answer was kept, and (an online plan) how it was
    served (the warm-start rule's :class:`Verdict`; None: not served by the rule) and how far
    above the optimum it expects to be (its excess over the atlas's prediction, %), and the
    refinement's line-search consistency: the largest difference between a step size
    optax's zoom line search took and the one the engine evaluated for it (0: every trial
    was evaluated where optax asked; a run that sees more fails, :mod:`jaxpallet.search.refine`)."""

    strategy: str = ""
    evaluations: int = 0
    generations: int = 0
    invalid: int = 0
    stop: StopReason = StopReason.EVALUATED
    history: tuple[float | None, ...] | None = None
    refine_stage_energy: tuple[float, ...] | None = None
    refine_stage_violation: tuple[float, ...] | None = None
    tightenings: int = 0
    fallback: Fallback = Fallback.NONE
    start_energy: float | None = None
    started_from: str = ""
    portfolio_choice: str = ""
    served: Verdict | None = field_added("0.3.0")
    expected_gap_pct: float | None = field_added("0.3.0")
    line_search_mismatch: float = field_added("0.3.0", 0.0)

    def then(self, later: SearchInfo) -> SearchInfo:
        """This stage followed by ``later``: evaluations added, the first stage's stop
        reason (an evolutionary stage's, before its refinement), each stage's own history
        and refinement energies kept."""
        return dataclasses.replace(
            later,
            evaluations=self.evaluations + later.evaluations,
            line_search_mismatch=max(self.line_search_mismatch, later.line_search_mismatch),
            generations=self.generations + later.generations,
            invalid=self.invalid + later.invalid,
            history=later.history if later.history is not None else self.history,
            refine_stage_energy=later.refine_stage_energy if later.refine_stage_energy is not None else self.refine_stage_energy,
            refine_stage_violation=(
                later.refine_stage_violation if later.refine_stage_violation is not None else self.refine_stage_violation
            ),
            stop=self.stop if self.stop is not StopReason.EVALUATED else later.stop,
            portfolio_choice=later.portfolio_choice or self.portfolio_choice,
        )

    def stop_text(self, feasibility: Feasibility) -> str:
        """The stop reason as results.json says it, with what was reported when the answer
        broke a limit (``refined; infeasible: speed of the waist at 1.012 x its bound``)."""
        text = self.stop.value
        if self.fallback is Fallback.START:
            return f"{text}; the answer broke a limit: the start, within the limits, is reported"
        if self.fallback is Fallback.INFEASIBLE:
            return f"{text}; infeasible: {feasibility.worst.describe()}"
        if self.fallback is Fallback.POLYNOMIAL:
            return f"{text}; the warm answers broke a limit: a polynomial path within them is reported"
        return text


# ----------------------------------------------------------------------------- runs


@dataclasses.dataclass(frozen=True)
class Reduction:
    """A run's change against a baseline run (positive: it saves energy), %, of the total
    in ``accounting`` and of the dissipation."""

    baseline: str
    accounting: str = json_field(legacy="paper")
    total_pct: float = json_field()
    dissipation_pct: float = json_field()


@dataclasses.dataclass(frozen=True)
class Gap:
    """A run's energy against the best known for the same problem
    (jaxpallet/best_known.csv): that energy, J, and the gap, % (positive:
    above it)."""

    best_known_J: float = json_field("energy_J")
    gap_pct: float = json_field()
    method: str = ""


@dataclasses.dataclass(frozen=True)
class RunRecord:
    """Everything results.json says of one run.

    The run: its name, law (``poly345``, ``poly4567``, ``fourier``), order M, samples of its
    grid, seed, search settings (plain data; None for a polynomial), boundary jerk
    (``free`` | ``zero``), scale power; for a Fourier law the decision dimension and the
    synthesis. What it reports: energies on its grid, the drive-level accountings, jerk,
    the largest violation of the boundary constraints, the quadrature check (relative
    change of the total with twice the samples; None for a polynomial law), feasibility
    on the dense grid, the search's outcome (None for a polynomial law), times; and, once
    known, the reduction against the job's baseline and the gap to the best known.
    """

    name: str
    law: str
    M: int | None
    samples: int = json_field(legacy=1000)
    seed: int | None = json_field()
    search: Mapping[str, Any] | None = json_field()
    boundary_jerk: str = json_field(legacy="free")
    scale_power: float = json_field(legacy=2.0)
    energy: Energy = json_field()
    drive: DriveEnergy = json_field()
    jerk: JerkSummary = json_field()
    boundary_error: float = json_field(legacy=0.0)
    limits: Feasibility = json_field()
    time: Timing = json_field(legacy=Timing())
    decision_dim: int | None = None
    synthesis: str | None = None
    quadrature_change_at_2N: float | None = None
    search_info: SearchInfo | None = json_field(FLAT, default=None)
    reduction: Reduction | None = json_field("reduction_vs_baseline", default=None)
    gap: Gap | None = json_field("best_known", default=None)

    @property
    def total(self) -> float:
        """The total energy W_S (eq 54) of joints 1-3, J."""
        return float(np.sum(np.asarray(self.energy.total)))

    @property
    def feasible(self) -> bool:
        return self.limits.feasible

    def headline(self, accounting: str = "paper") -> float:
        """The energy in an accounting (``paper``: the total W_S), J."""
        return self.total if accounting == "paper" else float(getattr(self.drive, accounting))


@dataclasses.dataclass(frozen=True)
class SweepRecord:
    """One order of a sweep (a line of sweep.jsonl): the run at that order (on the common
    report grid) and how the sweep got it.

    Attributes:
      run: the order's :class:`RunRecord` (its ``search`` holds the preset's name only).
      bucket: the bucket order whose compiled programs it ran.
      report_samples: the common report grid of every order.
      restarts: searches run at this order (seeds and starts); the best is kept.
      warm_start: this order started from the previous order's optimum.
      sweep_warm_starts: the sweep's setting.
      started_from: M of that optimum, or ``poly345``.
      chosen: ``search`` or ``warm_start``: which candidate is reported.
      search_energy: the kept search's total energy on the report grid, J.
      z: (3, 2M − 5) the decision vector of order M (2M − 7 with zero boundary jerk).
      fingerprint: the sweep's configuration fingerprint; energy_345: the 3-4-5 total, J.
      strategy: the search whose result was kept.
      reached: how the order was reached (``searched``, ``refined from M = k``,
        ``carried from M = k``, ``truncated from M = k``: the sweep's pass down, ``carried up
        from M = k``: its carry up; any of them then ``, polished``: the polish lowered it;
        empty in records of earlier versions).
    """

    run: RunRecord
    bucket: int
    report_samples: int
    restarts: int = json_field(legacy=1)
    warm_start: bool = json_field(legacy=False)
    sweep_warm_starts: bool = json_field()
    started_from: int | str = json_field(legacy="poly345")
    chosen: str = json_field(legacy="search")
    search_energy: float = json_field()
    z: np.ndarray = json_field()
    strategy: str = json_field(legacy="")
    fingerprint: str = ""
    energy_345: float | None = None
    reached: str = field_added("0.3.0", "")

    @property
    def M(self) -> int:
        return int(self.run.M)

    @property
    def total(self) -> float:
        return self.run.total
