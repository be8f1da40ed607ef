"""The runs of an ``optimize`` job: each a motion law, its settings and its search.

A *run* is a motion law (the 3-4-5 or 4-5-6-7 polynomial, or the Fourier law of order M
found by a search) with a seed and the limits its search enforces. ``cfg.runs`` lists them
(``experiment=paper``); with ``runs: null`` the job compares the 3-4-5 baseline with the
configured ``trajectory`` and ``search``. A run's ``limits`` (``none``, or settings over the
root ``limits:``) says what its search enforces; every run is checked against all limits.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from jaxpallet.errors import ConfigError
from jaxpallet.io.configs import load_preset
from jaxpallet.io.stores import result_fingerprint
from jaxpallet.model.drive import PAPER, EnergySpec
from jaxpallet.model.geometry import Cell
from jaxpallet.model.limits import DEFAULT, LimitsSpec, limits_from_config
from jaxpallet.motion.fourier import ORDER, check_order, samples_for_order
from jaxpallet.motion.synthesis import SYNTHESES
from jaxpallet.search.evolution import SearchSpec
from jaxpallet.spec import Choice, Maybe, Real, Whole, check_value, field, from_config, plain, settings

LAWS = ("poly345", "poly4567", "fourier")
POLYNOMIAL_LAWS = ("poly345", "poly4567")
SEED = Whole(min=0)
"""The rule for a PRNG seed."""


def check_seed(seed: Any, path: str = "seed") -> int:
    """A seed from config, as a whole number >= 0 (``seed=abc`` is a one-line error)."""
    return check_value(path, seed, SEED)


@dataclasses.dataclass(frozen=True)
class TrajectorySpec:
    """A motion law's settings (``configs/trajectory/*.yaml``).

    Attributes:
      law: ``poly345``, ``poly4567`` or ``fourier``.
      M: truncation order of the Fourier law (>= 3); unused by poly345.
      samples: midpoint cells; None: 1000 for poly345, max(1000, 8 M) for Fourier.
      synthesis: ``matmul``, ``fft`` or ``auto``.
      scale_power: harmonic n scaled by n^-p before the null space is taken.
    """

    SETTING = "trajectory setting"

    law: str = field(rule=Choice(LAWS))
    M: int | None = field(None, rule=Maybe(ORDER))
    samples: int | None = field(None, rule=Maybe(Whole(min=8)))
    synthesis: str = field("auto", rule=Choice(SYNTHESES))
    scale_power: float = field(2.0, rule=Real())

    def check(self, prefix: str) -> None:
        if self.law == "fourier" and self.M is None:
            raise ConfigError(f"{prefix}.M is missing: the Fourier law needs a truncation order (>= 3)")


@dataclasses.dataclass(frozen=True, kw_only=True)
class RunPlan:
    """One run: a law, its settings, the search that finds it (None for a polynomial), a
    seed, and the limits its search enforces (and every result is checked against).
    Built by :func:`run_plan`, which checks every value once."""

    name: str
    law: str
    M: int | None
    samples: int
    synthesis: str = "auto"
    scale_power: float = 2.0
    search: SearchSpec | None = None
    seed: int | None = None  # None for a polynomial law: nothing random about it
    limits: LimitsSpec = DEFAULT
    energy: EnergySpec = PAPER
    cell: Cell | None = field(None, added="0.3.0")  # the obstacles the motion must clear (None: none)
    detour: float = field(0.0, added="0.3.0")  # m: a polynomial law's path lifted by this at its middle (0: the law)

    @property
    def polynomial(self) -> bool:
        return self.law in POLYNOMIAL_LAWS

    def describe(self) -> dict[str, Any]:
        """The plan as plain data (what its fingerprint hashes; :func:`~jaxpallet.spec.settings`)."""
        return settings(self)


def load_search(name: str) -> SearchSpec:
    """The search preset ``configs/search/<name>.yaml`` (e.g. ``ga_paper``, ``gradient``)."""
    return from_config(SearchSpec, load_preset("search", name), "search")


def search_spec(search: str | Mapping | SearchSpec) -> SearchSpec:
    """A search preset's name, a mapping of search settings (``preset:`` names one to start
    from) or a :class:`SearchSpec` (taken as it is: it was checked when it was made), as a
    checked :class:`SearchSpec`."""
    if isinstance(search, SearchSpec):
        return search
    if isinstance(search, str):
        return load_search(search)
    if isinstance(search, Mapping) and "preset" in search:
        search = {**load_preset("search", search["preset"]), **{k: v for k, v in search.items() if k != "preset"}}
    return from_config(SearchSpec, search, "search")


def limits_spec(limits: LimitsSpec | Mapping | str | None) -> LimitsSpec:
    """None (the robot's defaults: speed and torque), ``"none"``, a mapping of ``limits:``
    settings or a :class:`LimitsSpec` (taken as it is), as a checked :class:`LimitsSpec`."""
    if limits is None:
        return DEFAULT
    if isinstance(limits, LimitsSpec):
        return limits
    return limits_from_config(limits)


def energy_spec(energy: EnergySpec | Mapping | None) -> EnergySpec:
    """None (the paper's accounting), a mapping of ``energy:`` settings or an
    :class:`EnergySpec` (taken as it is), as a checked :class:`EnergySpec`."""
    if energy is None:
        return PAPER
    if isinstance(energy, EnergySpec):
        return energy
    return from_config(EnergySpec, energy, "energy")


SAMPLES = Whole(min=8)


def run_plan(
    *,
    law: str = "fourier",
    M: int | None = None,
    search: str | Mapping | SearchSpec | None = None,
    limits: LimitsSpec | Mapping | str | None = None,
    seed: Any = 0,
    samples: int | None = None,
    name: str | None = None,
    energy: EnergySpec | Mapping | None = None,
    synthesis: str = "auto",
    scale_power: float = 2.0,
    cell: Cell | None = None,
    detour: float = 0.0,
) -> RunPlan:
    """The one way to make a :class:`RunPlan`, every value checked (each once: a spec
    object is taken as it is, a name or mapping is read and checked).

    Defaults: the samples of the report grid are 1000 for a polynomial law and
    max(1000, 8 M) for a Fourier law; the name is the law's, or ``M0=<M> <search>``; a
    Fourier law needs ``M`` (and a ``search`` to be searched: without one, a plan only
    assesses a given motion, as a sweep's orders are); a polynomial law has no search and
    no seed. ``cell``: what the motion must clear (:class:`~jaxpallet.model.geometry.Cell`);
    ``detour``: a polynomial law's path lifted by this many metres at its middle.
    """
    if not isinstance(cell, Cell | None):
        raise ConfigError(f"cell = {cell!r} must be a jaxpallet Cell (or None)")
    detour = check_value("detour", detour, Real(min=0.0, max=5.0))
    check_value("law", law, Choice(LAWS))
    check_value("trajectory.synthesis", synthesis, Choice(SYNTHESES))
    if law in POLYNOMIAL_LAWS:
        n = 1000 if samples is None else check_value("samples", samples, SAMPLES)
        return RunPlan(
            name=name or law, law=law, M=None, samples=n, synthesis=synthesis, scale_power=float(scale_power),
            limits=limits_spec(limits), energy=energy_spec(energy), cell=cell, detour=float(detour),
        )  # fmt: skip
    spec = None if search is None else search_spec(search)
    order = check_order(M)
    n = samples_for_order(order) if samples is None else check_value("samples", samples, SAMPLES)
    return RunPlan(
        name=name or f"M0={order} {spec.name if spec else 'fourier'}", law=law, M=order, samples=n, synthesis=synthesis,
        scale_power=float(scale_power), search=spec, seed=check_seed(seed), limits=limits_spec(limits), energy=energy_spec(energy),
        cell=cell,
    )  # fmt: skip


def _trajectory_settings(entry: Any) -> dict:
    if entry is None:
        raise ConfigError("a run needs a trajectory (poly345 or fourier)")
    if isinstance(entry, str):
        return load_preset("trajectory", entry)
    entry = dict(entry)
    law = entry.get("law")
    if law not in LAWS:
        raise ConfigError(f"trajectory.law = {law!r} must be one of {', '.join(LAWS)}")
    return {**load_preset("trajectory", law), **entry}


def _search_settings(entry: Any) -> dict | None:
    if entry is None:
        return None
    if isinstance(entry, str):
        return load_preset("search", entry)
    entry = dict(entry)
    preset = entry.pop("preset", None)
    return {**(load_preset("search", preset) if preset else {}), **entry}


def make_plan(
    name: str, trajectory: Mapping, search: Mapping | None, seed: Any, limits: LimitsSpec = DEFAULT, energy: EnergySpec = PAPER
) -> RunPlan:
    """A run of the config tree: its ``trajectory`` block (checked as a
    :class:`TrajectorySpec`) and ``search`` block, by :func:`run_plan`."""
    traj = from_config(TrajectorySpec, trajectory, "trajectory")
    polynomial = traj.law in POLYNOMIAL_LAWS
    if not polynomial and search is None:
        raise ConfigError(f"run {name!r}: a Fourier trajectory needs a search")
    return run_plan(
        law=traj.law, M=None if polynomial else traj.M, search=None if polynomial else search, limits=limits, seed=seed,
        samples=traj.samples, name=name, energy=energy, synthesis=traj.synthesis, scale_power=traj.scale_power,
    )  # fmt: skip


def _run_limits(entry: Any, root: Any, i: int) -> LimitsSpec:
    """A run's limits: ``none``, or its settings over the root ``limits:`` block."""
    if entry is None:
        return limits_from_config(root)
    if entry in ("none", "off", False):
        return limits_from_config("none")
    if not isinstance(entry, Mapping):
        raise ConfigError(f"runs[{i}].limits = {entry!r} must be none or a mapping of limits settings")
    return limits_from_config({**(root or {}), **entry}, f"runs[{i}].limits")


def plan_runs(cfg: Any) -> list[RunPlan]:
    """The runs of an ``optimize`` job, in order (the baseline first when implied)."""
    cfg = plain(cfg)
    seed = cfg.get("seed", 0)
    check_seed(seed)
    root_limits = cfg.get("limits") or {}
    energy = from_config(EnergySpec, cfg.get("energy"), "energy")
    if cfg.get("runs"):
        plans = []
        for i, entry in enumerate(cfg["runs"]):
            if not isinstance(entry, Mapping) or "name" not in entry:
                raise ConfigError(f"runs[{i}] needs a name and a trajectory")
            traj = _trajectory_settings(entry.get("trajectory"))
            limits = _run_limits(entry.get("limits"), root_limits, i)
            search = _search_settings(entry.get("search"))
            plans.append(make_plan(str(entry["name"]), traj, search, entry.get("seed", seed), limits, energy))
        names = [p.name for p in plans]
        if len(set(names)) != len(names):
            raise ConfigError(f"runs: names must be unique, got {names}")
        return plans
    traj = dict(cfg["trajectory"])
    limits = limits_from_config(root_limits)
    baseline = make_plan(str(cfg.get("baseline", "3-4-5")), load_preset("trajectory", "poly345"), None, seed, limits, energy)
    if traj.get("law") == "poly345":
        return [baseline]
    if traj.get("law") in POLYNOMIAL_LAWS:
        return [baseline, make_plan(str(traj["law"]), traj, None, seed, limits, energy)]
    search = dict(cfg["search"])
    name = f"M0={traj.get('M')} {search.get('name', 'search')}"
    return [baseline, make_plan(name, traj, search, seed, limits, energy)]


def plan_fingerprint(plan: RunPlan, robot, task) -> str:
    """A hash of everything that determines a run's result (its plan and the model:
    :func:`~jaxpallet.io.stores.result_fingerprint`, which adds JAX's version)."""
    return result_fingerprint({"plan": plan.describe()}, (robot, task))
