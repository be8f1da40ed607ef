"""The Python API for planning a motion: ``jaxpallet.optimize`` returns a :class:`Result`,
``jaxpallet.load_result`` reads one back from any ``optimize`` output folder.

A :class:`Result` is a motion with everything said about it: its law and decision vector,
its energy (per joint, and at the DC bus), its feasibility against the robot's limits, its
search history. It evaluates the motion at any times (``result.motion(t)``), gives the
Fourier coefficients, saves itself as an ``optimize`` output folder and exports the motion
for a robot controller (``result.export(...)``, :mod:`jaxpallet.plan.export`).
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import jax.numpy as jnp
import numpy as np

from jaxpallet._version import __version__
from jaxpallet.errors import ConfigError, DataFileError
from jaxpallet.io.configs import load_preset
from jaxpallet.io.files import atomic_write
from jaxpallet.io.records import RunStore
from jaxpallet.model.drive import PAPER, EnergySpec
from jaxpallet.model.energy import ENERGY_FIELDS, Energy
from jaxpallet.model.limits import DEFAULT, LimitsSpec, limits_from_config
from jaxpallet.model.load import load_robot, robot_config, robot_from_config, robot_from_parameters, robot_parameters
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task, joint_boundary, task_from_config
from jaxpallet.motion import fourier as F
from jaxpallet.motion import synthesis as S
from jaxpallet.motion.polynomial import poly345_coefficients, poly4567_coefficients, polynomial
from jaxpallet.motion.sampled import Motion
from jaxpallet.plan import export as X
from jaxpallet.plan.execute import RunOutput, execute
from jaxpallet.plan.runs import LAWS, POLYNOMIAL_LAWS, RunPlan, check_seed, plan_fingerprint
from jaxpallet.search.evolution import SearchSpec
from jaxpallet.search.layout import DEFAULT_LAYOUT, PopulationLayout
from jaxpallet.spec import Choice, Whole, check_value, from_config, plain


@dataclasses.dataclass(frozen=True)
class FourierCoefficients:
    """θ(t) = a0 + Σ_{n=1..M} (a_n cos nω0t + b_n sin nω0t) per joint (waist, shoulder,
    elbow), t from the start of the motion, ω0 = π / T.

    a0: (3,) rad; a, b: (3, M) rad (column n−1 is harmonic n); duration: T, s.
    """

    a0: np.ndarray
    a: np.ndarray
    b: np.ndarray
    duration: float

    @property
    def omega0(self) -> float:
        return float(np.pi / self.duration)


@dataclasses.dataclass
class Result:
    """A planned motion of a task (see the module's docstring).

    Attributes:
      robot, task: what it was planned for.
      plan: the run's settings (law, order, search, seed, limits, energy accounting).
      record: everything results.json says of it (energies, jerk, limits, history, times).
      z: the decision vector (Fourier laws), None for a polynomial law.
      series: time series on the run's grid, for figures (None when read back).
    """

    robot: Robot
    task: Task
    plan: RunPlan
    record: dict[str, Any]
    z: np.ndarray | None = None
    series: dict[str, np.ndarray] | None = None

    @property
    def name(self) -> str:
        return self.plan.name

    @property
    def law(self) -> str:
        return self.plan.law

    @property
    def M(self) -> int | None:
        return self.plan.M

    @property
    def energy(self) -> Energy:
        """Per-joint energies (waist, shoulder, elbow), J: the paper's model (eq 54-58)."""
        pj = self.record["energy"]["per_joint"]
        return Energy(**{k: np.asarray(pj[k]) for k in ENERGY_FIELDS})

    @property
    def total(self) -> float:
        """The total energy W_S (eq 54), J."""
        return float(self.record["energy"]["sum"]["total"])

    @property
    def drive(self) -> dict[str, float]:
        """The DC-bus accountings (:mod:`jaxpallet.model.drive`): paper, shared_bus,
        regenerative, brake (J) and peak_bus (W)."""
        if "drive" not in self.record:  # written before drive accounting existed
            self.record["drive"] = X.drive_of(self)
        return self.record["drive"]

    @property
    def limits(self) -> dict[str, Any]:
        """The feasibility record (:func:`jaxpallet.model.limits.check`); computed on
        first use for a result written before limits were checked."""
        if "limits" not in self.record:
            self.record["limits"] = X.limits_of(self)
        return self.record["limits"]

    @property
    def feasible(self) -> bool:
        """Whether the robot can run it (every limit within the tolerance)."""
        return bool(self.limits["feasible"])

    @property
    def history(self) -> list[float | None] | None:
        """The best energy after each generation of the evolutionary stage (None: none)."""
        return self.record.get("history")

    def _family(self) -> F.FourierFamily:
        return F.make_family(
            self.plan.M, float(self.task.duration), scale_power=self.plan.scale_power, zero_jerk=self.plan.limits.zero_jerk
        )

    def _boundary(self) -> tuple[Any, Any]:
        return joint_boundary(self.robot, self.task)

    def motion(self, t: Any) -> Motion:
        """q, q̇, q̈ and jerk of all four joints at times ``t`` (n,) from the start, s; each
        field (n, 4): rad, rad/s, rad/s², rad/s³."""
        t = jnp.asarray(t, dtype=jnp.float64).reshape(-1)
        q0, qf = self._boundary()
        T = self.task.duration
        if self.law in POLYNOMIAL_LAWS:
            return polynomial(self.law, q0, qf, T, t)
        family = self._family()
        c = F.coefficients(family, jnp.asarray(self.z).reshape(3, -1)[:, : family.dim_per_joint], q0[:3], qf[:3])
        wrist = "poly4567" if self.plan.limits.zero_jerk else "poly345"
        return S.with_wrist(S.evaluate_chunked(family, c, t), q0, qf, T, t, wrist)

    @property
    def coefficients(self) -> FourierCoefficients | np.ndarray:
        """For a Fourier law, its :class:`FourierCoefficients` (radians); for a polynomial
        law, the coefficients of t⁰, t¹, … per joint, (4, 6) or (4, 8)."""
        q0, qf = self._boundary()
        if self.law in POLYNOMIAL_LAWS:
            fn = poly345_coefficients if self.law == "poly345" else poly4567_coefficients
            return np.asarray(fn(q0, qf, self.task.duration))
        family = self._family()
        c = np.asarray(F.coefficients(family, jnp.asarray(self.z).reshape(3, -1), q0[:3], qf[:3]))
        return FourierCoefficients(a0=c[:, 0], a=c[:, 1::2], b=c[:, 2::2], duration=float(self.task.duration))

    def save(self, folder: str | Path) -> Path:
        """Write this result as an ``optimize`` output folder (``runs/<name>.json`` and
        ``.npz``, and results.json with this run added or replaced); returns the folder."""
        folder = Path(folder)
        RunStore(folder).save(self.name, plan_fingerprint(self.plan, self.robot, self.task), self.record, self.z)
        path = folder / "results.json"
        records = []
        if path.exists():
            records = [r for r in _read_results(folder).get("trajectories", []) if r.get("name") != self.name]
        write_results(folder, self.robot, self.task, [*records, self.record])
        return folder

    def export(self, path: str | Path | None = None, *, dt: float = 0.001, format: str = "csv", round_duration: bool = False) -> Path:
        """The motion at a fixed servo period for a robot controller (CSV, or a ROS 2
        ``trajectory_msgs/msg/JointTrajectory`` as YAML): see :mod:`jaxpallet.plan.export`."""
        return X.export(self, path, dt=dt, format=format, round_duration=round_duration)


# ----------------------------------------------------------------------------- optimize


def _search_spec(search: str | Mapping | SearchSpec) -> SearchSpec:
    if isinstance(search, str):
        return from_config(SearchSpec, load_preset("search", search), "search")
    return from_config(SearchSpec, search, "search")


def _limits_spec(limits: Any) -> LimitsSpec:
    if limits is None:
        return DEFAULT
    if isinstance(limits, LimitsSpec):
        return from_config(LimitsSpec, limits, "limits")
    return limits_from_config(limits)


def optimize(
    robot: Robot,
    task: Task,
    *,
    law: str = "fourier",
    M: int = 8,
    search: str | Mapping | SearchSpec = "hybrid",
    limits: LimitsSpec | Mapping | str | None = None,
    seed: int = 0,
    samples: int | None = None,
    progress: bool = False,
    name: str | None = None,
    energy: EnergySpec | Mapping | None = None,
    synthesis: str = "auto",
    scale_power: float = 2.0,
    layout: PopulationLayout = DEFAULT_LAYOUT,
    label: str = "",
) -> Result:
    """Plan a motion of ``task``: a polynomial law, or the minimum-energy Fourier motion of
    order ``M`` found by ``search``, under ``limits``.

    Args:
      robot, task: e.g. ``jaxpallet.load_robot()``, ``jaxpallet.load_task("paper")``.
      law: ``fourier``, ``poly345`` or ``poly4567``.
      M: the Fourier law's truncation order (>= 3).
      search: a preset name (``gradient``, ``hybrid``, ``cma``, ``ga_paper``, ...), a
        mapping of search settings or a :class:`~jaxpallet.search.evolution.SearchSpec`.
      limits: what the search enforces: None for the robot's defaults (speed and torque),
        ``"none"``, a mapping of ``limits:`` settings or a ``LimitsSpec``. Every result is
        checked against all the robot's limits anyway (``result.limits``).
      seed: the search's PRNG seed (same seed, same result).
      samples: midpoint cells of the grid (None: 1000, or max(1000, 8 M)).
      progress: print the search's progress (generation, best energy, time left).
      name: the result's name (None: e.g. ``M0=8 gradient``).
      energy: the accounting a search minimises (``{"objective": "shared_bus"}``; None:
        the paper's).
      synthesis, scale_power, layout: as in the ``trajectory`` and ``evaluator`` configs.

    Returns:
      a :class:`Result`.

    Raises:
      ConfigError, UnreachablePoseError: one-line errors naming the bad value.
    """
    if not isinstance(robot, Robot) or not isinstance(task, Task):
        raise ConfigError("optimize(robot, task, ...) needs a jaxpallet Robot and Task (load_robot(), load_task())")
    check_value("law", law, Choice(LAWS))
    limits_spec = _limits_spec(limits)
    energy_spec = from_config(EnergySpec, energy, "energy") if energy is not None else PAPER
    if law in POLYNOMIAL_LAWS:
        spec, order, seed_value = None, None, None
        n = 1000 if samples is None else check_value("samples", samples, Whole(min=8))
    else:
        spec = _search_spec(search)
        if not progress:
            spec = dataclasses.replace(spec, progress_every=0)
        order = check_value("M", M, F.ORDER)
        n = F.samples_for_order(order) if samples is None else check_value("samples", samples, Whole(min=8))
        seed_value = check_seed(seed)
    plan = RunPlan(
        name=name or (law if spec is None else f"M0={order} {spec.name}"),
        law=law,
        M=order,
        samples=n,
        synthesis=synthesis,
        scale_power=float(scale_power),
        search=spec,
        seed=seed_value,
        limits=limits_spec,
        energy=energy_spec,
    )
    joint_boundary(robot, task)  # an unreachable pose fails here, before any work
    output, z = execute(plan, robot, task, label=label or plan.name, layout=layout)
    return result_of(plan, robot, task, output, z)


def result_of(plan: RunPlan, robot: Robot, task: Task, output: RunOutput, z: np.ndarray | None) -> Result:
    """A :class:`Result` from an executed plan."""
    output.record["scale_power"] = plan.scale_power
    return Result(robot=robot, task=task, plan=plan, record=output.record, z=None if z is None else np.asarray(z), series=output.series)


# ----------------------------------------------------------------------------- results.json


def results_document(
    robot: Robot, task: Task, records: list[dict], baseline: str = "3-4-5", accounting: str = "paper", cfg: Any = None
) -> dict:
    """The results.json document of an output folder."""
    return {
        "jaxpallet_version": __version__,
        "created": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "robot": robot.name,
        "task": {
            "name": task.name,
            "start": np.asarray(task.start).tolist(),
            "end": np.asarray(task.end).tolist(),
            "duration": float(task.duration),
            "payload": float(task.payload),
        },
        "robot_parameters": robot_parameters(robot),
        "baseline": baseline,
        "accounting": accounting,
        "trajectories": records,
        "config": plain(cfg),
    }


def write_results(folder: Path, robot: Robot, task: Task, records: list[dict], **kwargs: Any) -> dict:
    """Write results.json (see :func:`results_document`); returns the document."""
    doc = results_document(robot, task, records, **kwargs)
    atomic_write(Path(folder) / "results.json", json.dumps(doc, indent=1, default=float))
    return doc


def _read_results(folder: Path) -> dict:
    path = Path(folder) / "results.json"
    if not path.is_file():
        raise DataFileError(f"{folder}: not an optimize output folder (no results.json)")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise DataFileError(f"{path}: not a results.json of jaxpallet (not JSON)") from None
    if not isinstance(doc, Mapping) or "task" not in doc or "trajectories" not in doc:
        raise DataFileError(f"{path}: not a results.json of jaxpallet (no task or trajectories)")
    return dict(doc)


def _robot_of(doc: Mapping[str, Any]) -> Robot:
    """The robot a results document was written for: its stored parameters, else (written
    by an earlier version) its composed robot config, with the limits it predates taken
    from the robot's config file, else the robot config of its name."""
    if doc.get("robot_parameters"):
        return robot_from_parameters(doc["robot_parameters"])
    cfg = plain((doc.get("config") or {}).get("robot"))
    if isinstance(cfg, Mapping):
        cfg = dict(cfg)
        if "limits" not in cfg:
            cfg["limits"] = robot_config(str(cfg.get("name", "md1200yj")))["limits"]
        return robot_from_config(cfg)
    return load_robot(str(doc.get("robot", "md1200yj")))


def _plan_of(record: Mapping[str, Any]) -> RunPlan:
    """The plan a run record describes (records of earlier versions lack some settings:
    their defaults then)."""
    limits = record.get("limits", {}).get("spec") if isinstance(record.get("limits"), Mapping) else None
    limits_spec = (
        from_config(LimitsSpec, limits, "limits")
        if limits
        else dataclasses.replace(DEFAULT, boundary_jerk=record.get("boundary_jerk", "free"))
    )
    search = record.get("search")
    return RunPlan(
        name=str(record["name"]),
        law=str(record["law"]),
        M=record.get("M"),
        samples=int(record.get("samples", 1000)),
        synthesis=str(record.get("synthesis", "auto")),
        scale_power=float(record.get("scale_power", 2.0)),
        search=from_config(SearchSpec, search, "search") if search else None,
        seed=record.get("seed"),
        limits=limits_spec,
        energy=PAPER if "drive" not in record else dataclasses.replace(PAPER, efficiency=record["drive"].get("efficiency", 0.9)),
    )


def load_result(folder: str | Path, run: str | None = None) -> Result:
    """The run ``run`` of an ``optimize`` output folder (written by this or an earlier
    version of jaxpallet); ``run=None`` takes the folder's only run.

    Raises:
      DataFileError: the folder is not an optimize output, or has no such run.
    """
    folder = Path(folder)
    doc = _read_results(folder)
    store = RunStore(folder)
    names = store.names() if store.folder.is_dir() else []
    if not names:
        raise DataFileError(f"{folder}: not an optimize output folder (no runs/)")
    if run is None:
        if len(names) != 1:
            raise DataFileError(f"{folder} holds {len(names)} runs ({', '.join(names)}): say which (run=...)")
        run = names[0]
    if run not in names:
        raise DataFileError(f"{folder}: no run named {run!r} (runs: {', '.join(names)})")
    record = store.load(run, with_z=False)[0]
    z = None
    if record["law"] not in POLYNOMIAL_LAWS:
        found = store.load(run)
        if found is None:
            raise DataFileError(f"{store.paths(run)[1]}: the decision vector of run {run!r} is missing")
        z = np.asarray(found[1])
    task = task_from_config(doc["task"])
    return Result(robot=_robot_of(doc), task=task, plan=_plan_of(record), record=dict(record), z=z)
