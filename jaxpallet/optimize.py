"""The ``optimize`` job: run and compare motion laws on one task, in one output folder.

A *run* is a motion law (the 3-4-5 polynomial, or the Fourier law of order M found by a
search) with a seed. ``cfg.runs`` lists them (``experiment=paper``); with ``runs: null``
the job compares the 3-4-5 baseline with the configured ``trajectory`` and ``search``.

Each finished run is written to ``<output>/runs/<slug>.json`` (and its decision vector to
``.npz``) atomically, with a fingerprint of everything that determines it; a rerun into
the same folder (``hydra.run.dir=...`` or ``output_dir=...``) reuses matching records, so
an interrupted job resumes with the run it was in. Then ``results.json``, the tables
(Markdown and CSV) and the figures are written from all records.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from omegaconf import OmegaConf

from jaxpallet import evaluator as ev
from jaxpallet import fourier as F
from jaxpallet import report
from jaxpallet._io import atomic_write_text
from jaxpallet.configs import as_plain, group_file
from jaxpallet.energy_model import Energy, TimeGrid, energy, power
from jaxpallet.errors import ConfigError
from jaxpallet.kinematics import forward_kinematics
from jaxpallet.robot import Robot, robot_from_config
from jaxpallet.search import SearchSpec, run_method
from jaxpallet.task import Task, joint_boundary, task_from_config
from jaxpallet.trajectory import Motion, jerk_summary, poly345

LAWS = ("poly345", "fourier")


# ----------------------------------------------------------------------------- planning


def load_preset(group: str, name: str) -> dict:
    """``configs/<group>/<name>.yaml`` as a dict."""
    return as_plain(OmegaConf.load(group_file(group, name)))


def run_slug(name: str) -> str:
    """The file name of a run's records in ``<output>/runs/``: ``M0=8 cma`` -> ``M0_8_cma``."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "run"


@dataclasses.dataclass(frozen=True)
class RunPlan:
    """One run: a law, its settings, the search that finds it (None for 3-4-5), a seed."""

    name: str
    law: str
    M: int | None
    samples: int
    synthesis: str
    scale_power: float
    search: SearchSpec | None
    seed: int | None  # None for the 3-4-5 law: nothing random about it

    @property
    def slug(self) -> str:
        return run_slug(self.name)

    def describe(self) -> dict[str, Any]:
        out = {k: v for k, v in dataclasses.asdict(self).items() if k != "search"}
        out["search"] = None if self.search is None else dataclasses.asdict(self.search)
        return out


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


def make_plan(name: str, trajectory: Mapping, search: Mapping | None, seed: int) -> RunPlan:
    """Check one run's settings and fix its sample count."""
    law = trajectory.get("law")
    if law not in LAWS:
        raise ConfigError(f"trajectory.law = {law!r} must be one of {', '.join(LAWS)}")
    M = None
    if law == "fourier":
        try:
            M = int(trajectory.get("M"))
        except (TypeError, ValueError):
            raise ConfigError(f"trajectory.M = {trajectory.get('M')!r} must be a whole number >= 3") from None
        if M < 3 or M != trajectory.get("M"):
            raise ConfigError(f"trajectory.M = {trajectory.get('M')!r} must be a whole number >= 3")
        if search is None:
            raise ConfigError(f"run {name!r}: a Fourier trajectory needs a search")
    samples = trajectory.get("samples")
    samples = F.samples_for_order(M) if samples is None and M else int(samples or 1000)
    if samples < 8:
        raise ConfigError(f"trajectory.samples = {samples} must be >= 8")
    synthesis = str(trajectory.get("synthesis", "auto"))
    if law == "fourier":
        F.resolve_synthesis(synthesis, M)
    return RunPlan(
        name=name,
        law=law,
        M=M,
        samples=samples,
        synthesis=synthesis,
        scale_power=float(trajectory.get("scale_power", 2.0)),
        search=None if law == "poly345" else SearchSpec.from_config(search),
        seed=None if law == "poly345" else int(seed),
    )


def plan_runs(cfg: Any) -> list[RunPlan]:
    """The runs of an ``optimize`` job, in order (the baseline first when implied)."""
    cfg = as_plain(cfg)
    seed = int(cfg.get("seed", 0))
    if cfg.get("runs"):
        plans = []
        for i, entry in enumerate(cfg["runs"]):
            if not isinstance(entry, Mapping) or "name" not in entry:
                raise ConfigError(f"runs[{i}] needs a name and a trajectory")
            traj = _trajectory_settings(entry.get("trajectory"))
            plans.append(make_plan(str(entry["name"]), traj, _search_settings(entry.get("search")), int(entry.get("seed", seed))))
        names = [p.name for p in plans]
        if len(set(names)) != len(names):
            raise ConfigError(f"runs: names must be unique, got {names}")
        return plans
    traj = dict(cfg["trajectory"])
    baseline = make_plan(str(cfg.get("baseline", "3-4-5")), load_preset("trajectory", "poly345"), None, seed)
    if traj.get("law") == "poly345":
        return [baseline]
    search = dict(cfg["search"])
    name = f"M0={traj.get('M')} {search.get('name', 'search')}"
    return [baseline, make_plan(name, traj, search, seed)]


def fingerprint(plan: RunPlan, robot: Robot, task: Task) -> str:
    """A hash of everything that determines a run's result."""
    leaves = [np.asarray(x).tolist() for x in jax.tree_util.tree_leaves((robot, task))]
    text = json.dumps({"plan": plan.describe(), "model": leaves, "jax": jax.__version__}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


# ----------------------------------------------------------------------------- execution


@dataclasses.dataclass
class RunOutput:
    """A finished run: its record (for results.json) and the series behind the figures."""

    record: dict[str, Any]
    series: dict[str, np.ndarray]


def _series(robot: Robot, grid: TimeGrid, m: Motion, payload) -> dict[str, np.ndarray]:
    p = power(robot, m.q[:, :3], m.qd[:, :3], m.qdd[:, :3], payload=payload)
    pose = forward_kinematics(robot, m.q)
    return {
        "t": np.asarray(grid.t),
        "q": np.asarray(m.q),
        "qd": np.asarray(m.qd),
        "qdd": np.asarray(m.qdd),
        "jerk": np.asarray(m.jerk),
        "mechanical_power": np.asarray(p.mechanical),
        "dissipation_power": np.asarray(p.dissipation),
        "total_power": np.asarray(p.total),
        "tool": np.asarray(pose[:, :3]),
    }


def _energy_record(e: Energy) -> dict[str, Any]:
    per_joint = e.as_dict()
    return {"per_joint": per_joint, "sum": {k: float(np.sum(v)) for k, v in per_joint.items()}}


_trajectory_energy = jax.jit(ev.trajectory_energy)
_motion = jax.jit(ev.motion)
_energy = jax.jit(energy)


def execute_poly345(plan: RunPlan, robot: Robot, task: Task) -> tuple[RunOutput, None]:
    t0 = time.perf_counter()
    q0, qf = joint_boundary(robot, task)
    grid = TimeGrid.midpoint(task.duration, plan.samples)
    m = poly345(q0, qf, task.duration, grid.t)
    e = _energy(robot, grid, m.q, m.qd, m.qdd, payload=task.payload)
    wall = time.perf_counter() - t0
    ends = poly345(q0, qf, task.duration, jnp.stack([jnp.zeros(()), task.duration]))
    boundary = max(
        float(jnp.max(jnp.abs(ends.q - jnp.stack([q0, qf])))), float(jnp.max(jnp.abs(ends.qd))), float(jnp.max(jnp.abs(ends.qdd)))
    )
    record = {
        **_common_record(plan),
        "energy": _energy_record(e),
        "jerk": jerk_summary(m.jerk, grid.weights),
        "boundary_error": boundary,
        "evaluations": 1,
        "time": {"compile_s": 0.0, "run_s": wall, "wall_s": wall},
    }
    return RunOutput(record, _series(robot, grid, m, task.payload)), None


def _common_record(plan: RunPlan) -> dict[str, Any]:
    s = plan.search
    return {
        "name": plan.name,
        "law": plan.law,
        "M": plan.M,
        "samples": plan.samples,
        "seed": plan.seed,
        "search": None if s is None else dataclasses.asdict(s),
    }


def execute_fourier(
    plan: RunPlan,
    robot: Robot,
    task: Task,
    z: np.ndarray | None = None,
    label: str = "",
    layout: ev.PopulationLayout = ev.DEFAULT_LAYOUT,
) -> tuple[RunOutput, np.ndarray]:
    """Search (or, with ``z`` given, only re-evaluate) a Fourier run."""
    t_start = time.perf_counter()
    settings = {"samples": plan.samples, "synthesis": plan.synthesis, "scale_power": plan.scale_power}
    problem = ev.make_problem(robot, task, plan.M, layout=layout, **settings)
    spec = plan.search
    search_info: dict[str, Any] = {}
    if z is None:
        z0 = ev.poly345_start(robot, task, problem) if spec.init == "poly345" else jnp.zeros(problem.dim)
        z, search_info = run_method(spec, problem, z0, plan.seed, label=label or plan.name)
        search_info["strategy"] = spec.resolved_strategy(problem.dim)
        search_info["start_energy"] = float(jnp.sum(_trajectory_energy(problem, z0).total))
    z = jnp.asarray(z)
    e = _trajectory_energy(problem, z)
    m = _motion(problem, z)
    # Quadrature check: the same motion with twice the samples.
    fine = ev.make_problem(robot, task, plan.M, **{**settings, "samples": 2 * plan.samples})
    e_fine = float(jnp.sum(_trajectory_energy(fine, z).total))
    boundary = float(F.boundary_error(problem.family, z.reshape(3, -1), problem.q0[:3], problem.qf[:3]))
    total = float(jnp.sum(e.total))
    record = {
        **_common_record(plan),
        "decision_dim": problem.dim,
        "synthesis": problem.synthesis,
        "energy": _energy_record(e),
        "jerk": jerk_summary(m.jerk, problem.grid.weights),
        "boundary_error": boundary,
        "quadrature_change_at_2N": abs(e_fine - total) / total,
        **{k: v for k, v in search_info.items() if k != "time"},
        "time": search_info.get("time", {"compile_s": 0.0, "run_s": 0.0}),
    }
    record["time"]["wall_s"] = time.perf_counter() - t_start
    return RunOutput(record, _series(robot, problem.grid, m, task.payload)), np.asarray(z)


def execute(
    plan: RunPlan,
    robot: Robot,
    task: Task,
    z: np.ndarray | None = None,
    label: str = "",
    layout: ev.PopulationLayout = ev.DEFAULT_LAYOUT,
) -> tuple[RunOutput, np.ndarray | None]:
    if plan.law == "poly345":
        return execute_poly345(plan, robot, task)
    return execute_fourier(plan, robot, task, z, label, layout)


# ----------------------------------------------------------------------------- the job


def layout_from_config(cfg: Any) -> ev.PopulationLayout:
    """The population layout of ``cfg.evaluator`` (devices, chunk size)."""
    e = as_plain(cfg.get("evaluator") or {})
    return ev.make_layout(e.get("devices", 1), e.get("chunk_size", "auto"))


def output_directory(cfg: Any) -> Path:
    """``cfg.output_dir``, else Hydra's run folder, else ``outputs/<job>``."""
    if cfg.get("output_dir"):
        return Path(str(cfg.get("output_dir")))
    try:
        from hydra.core.hydra_config import HydraConfig

        return Path(HydraConfig.get().runtime.output_dir)
    except (ValueError, ImportError):
        return Path("outputs") / str(cfg.get("job", "optimize"))


def _load_cached(run_dir: Path, plan: RunPlan, fp: str) -> tuple[dict, np.ndarray | None] | None:
    path = run_dir / f"{plan.slug}.json"
    if not path.exists():
        return None
    try:
        doc = json.loads(path.read_text())
    except json.JSONDecodeError:
        return None  # a torn file cannot happen (atomic writes), but never trust one
    if doc.get("fingerprint") != fp:
        return None
    z = None
    if plan.law == "fourier":
        npz = run_dir / f"{plan.slug}.npz"
        if not npz.exists():
            return None
        z = np.load(npz)["z"]
    return doc["record"], z


def _save(run_dir: Path, plan: RunPlan, fp: str, record: dict, z: np.ndarray | None) -> None:
    run_dir.mkdir(parents=True, exist_ok=True)
    if z is not None:
        tmp = run_dir / f".{plan.slug}.npz.tmp.npz"
        np.savez(tmp, z=z)
        tmp.replace(run_dir / f"{plan.slug}.npz")
    atomic_write_text(run_dir / f"{plan.slug}.json", json.dumps({"fingerprint": fp, "record": record}, indent=1))


def run(cfg: Any) -> dict[str, Any]:
    """Run every planned run (resuming finished ones), then write results and reports."""
    robot = robot_from_config(cfg.robot)
    task = task_from_config(cfg.task)
    joint_boundary(robot, task)  # an unreachable pose fails here, before any work
    plans = plan_runs(cfg)
    layout = layout_from_config(cfg)
    out = output_directory(cfg)
    run_dir = out / "runs"
    outputs: list[RunOutput] = []
    print(f"jaxpallet: {len(plans)} run(s) on task '{task.name}', output in {out}", flush=True)
    for i, plan in enumerate(plans, 1):
        fp = fingerprint(plan, robot, task)
        label = f"[{i}/{len(plans)}] {plan.name}"
        cached = _load_cached(run_dir, plan, fp) if cfg.get("resume", True) else None
        if cached is not None:
            record, z = cached
            output, _ = execute(plan, robot, task, z=z, layout=layout)  # re-evaluates z: the figures need the series
            output.record = record  # the record as first computed (times included)
            print(f"{label}: resumed from {run_dir / (plan.slug + '.json')}", flush=True)
        else:
            if plan.law == "fourier":
                dims = 3 * F.n_free(plan.M)
                strategy = plan.search.resolved_strategy(dims)
                print(f"{label}: Fourier M = {plan.M}, {dims} free values, {plan.samples} samples, {strategy}", flush=True)
            output, z = execute(plan, robot, task, label=label, layout=layout)
            _save(run_dir, plan, fp, output.record, z)
        outputs.append(output)
        r = output.record
        extra = ""
        if plan.law == "fourier":
            t = r["time"]
            extra = f", {r['evaluations']} evaluations, compile {t['compile_s']:.1f} s, run {t['run_s']:.1f} s"
        print(
            f"{label}: total {r['energy']['sum']['total']:.2f} J, dissipation {r['energy']['sum']['dissipation']:.2f} J{extra}",
            flush=True,
        )
    results = report.write_all(
        out, cfg, robot, task, outputs, baseline=str(cfg.get("baseline", "3-4-5")), figures=bool(cfg.get("figures", True))
    )
    print(report.table16_markdown(results), flush=True)
    print(f"\nwrote {out / 'results.json'}", file=sys.stderr, flush=True)
    return results


__all__ = ["RunOutput", "RunPlan", "execute", "plan_runs", "run"]
