"""The Python API for planning a motion: ``jaxpallet.optimize`` returns a :class:`Result`,
``jaxpallet.load_result`` reads one back from any ``optimize`` output folder.

A :class:`Result` is a motion with everything said about it: its plan, its typed record
(:class:`~jaxpallet.records.RunRecord`: energies per joint and at the DC bus,
feasibility, jerk, the search's outcome, times) and its decision vector. It evaluates the
motion at any times (``result.motion(t)``), gives the Fourier coefficients and the time
series behind the figures, saves itself as an ``optimize`` output folder and exports the
motion for a robot controller (``result.export(...)``, :mod:`jaxpallet.plan.export`).

``optimize(..., folder=...)`` resumes: a finished run with the same settings in that
folder is read back instead of searched again (the command line's ``optimize`` job runs
every run this way, so the two never differ).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import jax.numpy as jnp
import numpy as np

from jaxpallet.errors import ConfigError, DataFileError
from jaxpallet.io.record_json import results_document
from jaxpallet.io.results import read_results_file, write_results_file
from jaxpallet.io.stores import RunStore
from jaxpallet.model.drive import PAPER, EnergySpec
from jaxpallet.model.energy import power
from jaxpallet.model.geometry import Cell
from jaxpallet.model.kinematics import forward_kinematics
from jaxpallet.model.limits import DEFAULT, LimitsSpec
from jaxpallet.model.load import load_robot, robot_config, robot_from_config, robot_from_parameters, robot_parameters
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task, check_ends_clear, joint_boundary, task_from_config
from jaxpallet.motion.fourier import FourierFamily, coefficients, make_family
from jaxpallet.motion.grid import TimeGrid
from jaxpallet.motion.polynomial import detoured, poly345_coefficients, poly4567_coefficients, polynomial
from jaxpallet.motion.sampled import Motion
from jaxpallet.motion.synthesis import evaluate_chunked, with_wrist
from jaxpallet.plan import export, view
from jaxpallet.plan.assess import detour_bump
from jaxpallet.plan.best_known import with_gap
from jaxpallet.plan.execute import evaluate, execute
from jaxpallet.plan.runs import POLYNOMIAL_LAWS, RunPlan, plan_fingerprint, run_plan
from jaxpallet.records import DriveEnergy, Energy, Feasibility, RunRecord
from jaxpallet.search.evolution import SearchSpec
from jaxpallet.search.layout import DEFAULT_LAYOUT, PopulationLayout
from jaxpallet.spec import from_config, plain

DEFAULT_SEARCH = "best"
"""The search preset :func:`optimize` uses unless told otherwise."""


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


@dataclasses.dataclass(frozen=True)
class MotionSeries:
    """A result's motion on its grid, for figures: times (N,) s; q, q̇, q̈, jerk (N, 4);
    mechanical, dissipation and total power (N, 3) W; the DC bus power (N,) W; the tool
    path (N, 3) m."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    jerk: np.ndarray
    mechanical_power: np.ndarray
    dissipation_power: np.ndarray
    total_power: np.ndarray
    bus_power: np.ndarray
    tool: np.ndarray


@dataclasses.dataclass
class Result:
    """A planned motion of a task (see the module's docstring).

    Attributes:
      robot, task: what it was planned for.
      plan: the run's settings (law, order, search, seed, limits, energy accounting).
      record: what the run reports (:class:`~jaxpallet.records.RunRecord`).
      z: the decision vector (Fourier laws), None for a polynomial law.
      resumed: read back from an output folder rather than planned now.
      boundary: the task's joint angles (4,) at S0 and Sf (None: computed by inverse
        kinematics on first use, once).
    """

    robot: Robot
    task: Task
    plan: RunPlan
    record: RunRecord
    z: np.ndarray | None = None
    resumed: bool = False
    boundary: tuple[Any, Any] | None = None

    def joint_boundary(self) -> tuple[Any, Any]:
        """The task's joint angles (4,) at S0 and Sf (inverse kinematics, once)."""
        if self.boundary is None:
            self.boundary = joint_boundary(self.robot, self.task)
        return self.boundary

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
        return self.record.energy

    @property
    def total(self) -> float:
        """The total energy W_S (eq 54), J."""
        return self.record.total

    @property
    def drive(self) -> DriveEnergy:
        """The DC-bus accountings (:mod:`jaxpallet.model.drive`): paper, shared_bus,
        regenerative, brake (J), peak_bus (W) and the efficiency they assume."""
        return self.record.drive

    @property
    def limits(self) -> Feasibility:
        """The feasibility against the robot's limits, on the dense grid."""
        return self.record.limits

    @property
    def feasible(self) -> bool:
        """Whether the robot can run it (every limit within the tolerance)."""
        return self.record.feasible

    @property
    def history(self) -> tuple[float | None, ...] | None:
        """The best energy after each generation of the evolutionary stage (None: none)."""
        info = self.record.search_info
        return None if info is None else info.history

    def _coefficients(self) -> tuple[FourierFamily, jnp.ndarray]:
        q0, qf = self.joint_boundary()
        family = make_family(
            self.plan.M, float(self.task.duration), scale_power=self.plan.scale_power, zero_jerk=self.plan.limits.zero_jerk
        )
        z = jnp.asarray(self.z).reshape(3, -1)[:, : family.dim_per_joint]
        return family, coefficients(family, z, q0[:3], qf[:3])

    def motion(self, t: Any) -> Motion:
        """q, q̇, q̈ and jerk of all four joints at times ``t`` (n,) from the start, s; each
        field (n, 4): rad, rad/s, rad/s², rad/s³."""
        t = jnp.asarray(t, dtype=jnp.float64).reshape(-1)
        q0, qf = self.joint_boundary()
        T = self.task.duration
        if self.law in POLYNOMIAL_LAWS and self.plan.detour:  # the law's path lifted at its middle (a cell's detour)
            return detoured(self.law, q0, qf, T, t, jnp.asarray(detour_bump(self.robot, self.law, q0, qf, float(T), self.plan.detour)))
        if self.law in POLYNOMIAL_LAWS:
            return polynomial(self.law, q0, qf, T, t)
        family, c = self._coefficients()
        return with_wrist(evaluate_chunked(family, c, t), q0, qf, T, t, self.plan.limits.wrist_law)

    @property
    def coefficients(self) -> FourierCoefficients | np.ndarray:
        """For a Fourier law, its :class:`FourierCoefficients` (radians); for a polynomial
        law, the coefficients of t⁰, t¹, … per joint, (4, 6) or (4, 8); a law lifted by a
        detour (``plan.detour``) adds its bump β 64 s³ (1 − s)³, s = t/T: (4, 7) or (4, 8)."""
        if self.law in POLYNOMIAL_LAWS:
            q0, qf = self.joint_boundary()
            T = float(self.task.duration)
            fn = poly345_coefficients if self.law == "poly345" else poly4567_coefficients
            c = np.asarray(fn(q0, qf, T))
            if self.plan.detour:
                beta = detour_bump(self.robot, self.law, q0, qf, T, self.plan.detour)
                c = np.pad(c, ((0, 0), (0, max(0, 7 - c.shape[1]))))
                for n, k in ((3, 64.0), (4, -192.0), (5, 192.0), (6, -64.0)):  # 64 (s³ − 3 s⁴ + 3 s⁵ − s⁶)
                    c[:, n] += k * beta / T**n
            return c
        c = np.asarray(self._coefficients()[1])
        return FourierCoefficients(a0=c[:, 0], a=c[:, 1::2], b=c[:, 2::2], duration=float(self.task.duration))

    @property
    def series(self) -> MotionSeries:
        """The motion, its powers and the tool path on the run's grid (for figures)."""
        grid = TimeGrid.midpoint(self.task.duration, self.plan.samples)
        m = self.motion(grid.t)
        p = power(self.robot, m.q[:, :3], m.qd[:, :3], m.qdd[:, :3], payload=self.task.payload)
        fields = {"t": grid.t, "q": m.q, "qd": m.qd, "qdd": m.qdd, "jerk": m.jerk, "mechanical_power": p.mechanical}
        fields.update(dissipation_power=p.dissipation, total_power=p.total, bus_power=np.sum(np.asarray(p.shaft + p.copper), axis=-1))
        fields["tool"] = forward_kinematics(self.robot, m.q)[:, :3]
        return MotionSeries(**{k: np.asarray(v) for k, v in fields.items()})

    def save(self, folder: str | Path) -> Path:
        """Write this result as an ``optimize`` output folder (``runs/<name>.json`` and
        ``.npz``, and results.json with this run added or replaced); returns the folder."""
        folder = Path(folder)
        RunStore(folder).save(self.name, plan_fingerprint(self.plan, self.robot, self.task), self.record, self.z)
        store = RunStore(folder)
        others = [store.load(n, with_z=False)[0] for n in store.names() if n != self.name]
        write_results(folder, self.robot, self.task, [*others, self.record])
        return folder

    def motion_view(self) -> view.MotionView:
        """This motion as the 3-D view shows it (:mod:`jaxpallet.plan.view`)."""
        feasible = "within the robot's limits" if self.feasible else f"breaks {self.limits.worst.limit} ({self.limits.worst.ratio:.2f}x)"
        T, payload = float(self.task.duration), float(self.task.payload)
        summary = f"{self.name}: W_S = {self.total:.1f} J over T = {T:g} s, payload {payload:g} kg, {feasible}"
        return view.motion_view(
            self.robot, self.motion, float(self.task.duration), name=self.name, summary=summary, payload=float(self.task.payload),
            energy=self.energy, cell=self.plan.cell,
        )  # fmt: skip

    def view(self, path: str | Path = "view.html", *, title: str | None = None) -> Path:
        """Write the 3-D view of this motion, a self-contained HTML page (a folder: its
        ``view.html``), and return its path: the robot running the motion, the tool path
        coloured by the power drawn, the joints' angles, speeds and torques, the energy
        table (:mod:`jaxpallet.plan.view`; needs ``jaxpallet[view]``)."""
        return view.write_page(path, title or f"jaxpallet: {self.name}", [self.motion_view()], picker="run")

    def export(self, path: str | Path | None = None, *, dt: float = 0.001, format: str = "csv", round_duration: bool = False) -> Path:
        """The motion at a fixed servo period for a robot controller (CSV, or a ROS 2
        ``trajectory_msgs/msg/JointTrajectory`` as YAML): see :mod:`jaxpallet.plan.export`."""
        return export.export(self, path, dt=dt, format=format, round_duration=round_duration)


# ----------------------------------------------------------------------------- optimize


def optimize(
    robot: Robot,
    task: Task,
    *,
    law: str = "fourier",
    M: int = 8,
    search: str | Mapping | SearchSpec = DEFAULT_SEARCH,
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
    folder: str | Path | None = None,
    resume: bool = True,
    cell: Cell | None = None,
) -> Result:
    """Plan a motion of ``task``: a polynomial law, or the minimum-energy Fourier motion of
    order ``M`` found by ``search``, under ``limits`` (and clear of ``cell``'s obstacles).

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
      label: what progress lines call the run (None: its name).
      folder: an ``optimize`` output folder: a finished run of the same settings there is
        read back instead of planned again (unless ``resume`` is false), and a new result
        is saved there.
      cell: the obstacles the motion must clear and the box the tool carries
        (:class:`~jaxpallet.model.geometry.Cell`; None: none). Its clearance is a limit like the
        others: enforced by the search (``cell.enforce``) and checked on the dense grid.

    Returns:
      a :class:`Result`.

    Raises:
      ConfigError, UnreachablePoseError: one-line errors naming the bad value.
    """
    plan = run_plan(
        law=law, M=M, search=search, limits=limits, seed=seed, samples=samples, name=name, energy=energy, synthesis=synthesis,
        scale_power=scale_power, cell=cell,
    )  # fmt: skip
    return optimize_plan(robot, task, plan, progress=progress, layout=layout, label=label, folder=folder, resume=resume)


def optimize_plan(
    robot: Robot,
    task: Task,
    plan: RunPlan,
    *,
    progress: bool = False,
    layout: PopulationLayout = DEFAULT_LAYOUT,
    label: str = "",
    folder: str | Path | None = None,
    resume: bool = True,
) -> Result:
    """:func:`optimize` of a :class:`~jaxpallet.plan.runs.RunPlan` (from
    :func:`~jaxpallet.plan.runs.run_plan`, its settings checked there)."""
    if not isinstance(robot, Robot) or not isinstance(task, Task):
        raise ConfigError("optimize(robot, task, ...) needs a jaxpallet Robot and Task (load_robot(), load_task())")
    boundary = joint_boundary(robot, task)  # once per task (an unreachable pose fails here, before any work)
    if plan.cell is not None:
        check_ends_clear(robot, task, plan.cell, boundary)
    if folder is not None and resume:
        found = RunStore(Path(folder)).load(plan.name, plan_fingerprint(plan, robot, task), with_z=not plan.polynomial)
        if found is not None:
            return Result(robot=robot, task=task, plan=plan, record=found[0], z=found[1], resumed=True, boundary=boundary)
    record, z = execute(plan, robot, task, boundary=boundary, label=label or plan.name, layout=layout, progress=progress)
    result = Result(robot=robot, task=task, plan=plan, record=with_gap(record, robot, task, plan), z=z, boundary=boundary)
    if folder is not None:
        result.save(folder)
    return result


# ----------------------------------------------------------------------------- results.json


def task_document(task: Task) -> dict[str, Any]:
    """A task as results.json holds it."""
    return {
        "name": task.name,
        "start": np.asarray(task.start).tolist(),
        "end": np.asarray(task.end).tolist(),
        "duration": float(task.duration),
        "payload": float(task.payload),
    }


def write_results(folder: Path, robot: Robot, task: Task, records: list[RunRecord], **kwargs: Any) -> dict:
    """Write results.json (:func:`jaxpallet.io.record_json.results_document`, by
    :mod:`jaxpallet.io.results`); returns the document."""
    doc = results_document(robot.name, task_document(task), robot_parameters(robot), records, **kwargs)
    write_results_file(Path(folder), doc)
    return doc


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


def plan_of(record: RunRecord) -> RunPlan:
    """The plan a run record describes (records of earlier versions lack some settings:
    their defaults then)."""
    limits = None if record.limits is None else record.limits.spec
    limits_spec_ = from_config(LimitsSpec, limits, "limits") if limits else dataclasses.replace(DEFAULT, boundary_jerk=record.boundary_jerk)
    energy = PAPER if record.drive is None else dataclasses.replace(PAPER, efficiency=float(record.drive.efficiency))
    search = from_config(SearchSpec, record.search, "search") if record.search else None
    return run_plan(
        law=record.law, M=record.M, search=search, limits=limits_spec_, seed=record.seed, samples=record.samples, name=record.name,
        energy=energy, synthesis=record.synthesis or "auto", scale_power=record.scale_power,
    )  # fmt: skip


def load_result(folder: str | Path, run: str | None = None) -> Result:
    """The run ``run`` of an ``optimize`` output folder (written by this or an earlier
    version of jaxpallet); ``run=None`` takes the folder's only run.

    Raises:
      DataFileError: the folder is not an optimize output, or has no such run.
    """
    folder = Path(folder)
    doc = read_results_file(folder)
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
    if record.law not in POLYNOMIAL_LAWS:
        found = store.load(run)
        if found is None:
            raise DataFileError(f"{store.paths(run)[1]}: the decision vector of run {run!r} is missing")
        z = np.asarray(found[1])
    robot, task, plan = _robot_of(doc), task_from_config(doc["task"]), plan_of(record)
    if record.drive is None or record.limits is None:  # written before drive accounting or limits existed
        fresh = evaluate(plan, robot, task, z)
        record = dataclasses.replace(record, drive=record.drive or fresh.drive, limits=record.limits or fresh.limits)
    return Result(robot=robot, task=task, plan=plan, record=record, z=z, resumed=True)
