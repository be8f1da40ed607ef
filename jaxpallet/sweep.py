"""The sweep over the truncation order M (the paper's Figure 18): fast, monotone, resumable.

Each order M ∈ {start, start + step, …, stop} is optimised in turn. With warm starts the
optimum of the previous order embeds exactly into M's decision space
(:func:`jaxpallet.fourier.embed`) and is the start of M's search; since the family of M
contains that of M − 1, the best energy can only fall with M, and the sweep makes sure
the curve it reports does: every order's result is the better, on one common report grid,
of its own search and the embedded previous optimum.

Speed: orders are grouped in buckets (``sweep.buckets``); all orders of a bucket share one
compiled search, refinement and report program (their arrays are padded to the bucket's
size, the unused values masked), so 598 orders mean one compilation per bucket, not 598.
The evolutionary stage runs only up to ``sweep.evolution_max_order`` (where its global
exploration pays); above it a warm-started gradient refinement does the work.

Robustness: each finished order is appended to ``<output>/sweep.jsonl`` as one line (its
energies, jerk, constraint error, times, and its decision vector), written with a single
``write`` and ``fsync``; a rerun into the same output folder skips the finished orders and
continues the chain from the last one, so an interrupt loses at most the order in flight.
A torn last line (a kill mid-write) is dropped on resume.

The same per-order records come from a Hydra multirun, one process per order
(``job=sweep_point``, see the README); ``python -m jaxpallet.sweep report DIR ...`` gathers
any of them into one table and Figure 18.
"""

from __future__ import annotations

import argparse
import base64
import dataclasses
import hashlib
import json
import os
import sys
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet import evaluator as ev
from jaxpallet import fourier as F
from jaxpallet._io import atomic_write_text, pyplot, save_figure
from jaxpallet.configs import as_plain, reject_unknown_keys
from jaxpallet.energy_model import energy
from jaxpallet.errors import ConfigError, DataFileError
from jaxpallet.optimize import _energy_record, layout_from_config, output_directory
from jaxpallet.paper import FIGURE_18_MINIMUM
from jaxpallet.refine import RefineSpec
from jaxpallet.robot import Robot, robot_from_config
from jaxpallet.search import SearchSpec, run_method
from jaxpallet.task import Task, joint_boundary, task_from_config
from jaxpallet.trajectory import jerk_summary, poly345

RESULTS_FILE = "sweep.jsonl"


@dataclasses.dataclass(frozen=True)
class SweepSpec:
    """How to sweep M. See ``configs/experiment/sweep_m.yaml``."""

    start: int = 3
    stop: int = 600
    step: int = 1
    warm_start: bool = True
    buckets: tuple[int, ...] = (8, 16, 32, 64, 128, 256, 400, 600)
    evolution_max_order: int | None = None
    evolution_restarts: int = 1
    warm_refine: RefineSpec | None = None
    samples_per_harmonic: int = 8
    min_samples: int = 1000
    report_samples: int | None = None

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any]) -> SweepSpec:
        reject_unknown_keys(cls, cfg, "sweep", "sweep setting")
        kw = dict(cfg)
        if kw.get("buckets") is not None:
            kw["buckets"] = tuple(int(b) for b in kw["buckets"])
        if kw.get("warm_refine") is not None:
            kw["warm_refine"] = RefineSpec.from_config(kw["warm_refine"])
        spec = cls(**kw)
        spec.check()
        return spec

    def check(self) -> None:
        def bad(key, why):
            raise ConfigError(f"sweep.{key} = {getattr(self, key)!r} {why}")

        for key in ("start", "stop", "step", "samples_per_harmonic", "min_samples", "evolution_restarts"):
            if not isinstance(getattr(self, key), int) or getattr(self, key) < 1:
                bad(key, "must be a whole number >= 1")
        if self.start < 3:
            bad("start", "must be >= 3 (the lowest order with a free value)")
        if self.stop < self.start:
            bad("stop", f"must be >= sweep.start = {self.start}")
        if not self.buckets or max(self.buckets) < self.stop:
            bad("buckets", f"must include an order >= sweep.stop = {self.stop}")
        if self.report_samples is not None and self.report_samples < self.samples_for(self.stop):
            bad("report_samples", f"must be >= {self.samples_for(self.stop)}, the sample count of the largest order")

    def orders(self) -> list[int]:
        return list(range(self.start, self.stop + 1, self.step))

    def bucket(self, M: int) -> int:
        return F.bucket_order(M, self.buckets)

    def samples_for(self, M: int) -> int:
        """Optimisation grid of M: the sample count of its bucket."""
        return F.samples_for_order(F.bucket_order(M, self.buckets), base=self.min_samples, per_harmonic=self.samples_per_harmonic)

    @property
    def common_samples(self) -> int:
        """The report grid, one for every order (so embedded optima compare exactly)."""
        return self.report_samples or self.samples_for(self.stop)


# ----------------------------------------------------------------------------- records


def pack(z: np.ndarray, M: int, bucket_dim: int) -> str:
    """The decision vector of order M, without bucket padding, as base64 float64."""
    zz = np.asarray(z, dtype="<f8").reshape(3, bucket_dim)[:, : F.n_free(M)]
    return base64.b64encode(zz.tobytes()).decode()


def unpack(text: str, M: int) -> np.ndarray:
    """(3, 2M − 5) from :func:`pack`."""
    return np.frombuffer(base64.b64decode(text), dtype="<f8").reshape(3, F.n_free(M)).copy()


class SweepStore:
    """The per-order records of a sweep: a JSON-lines file, appended atomically."""

    def __init__(self, path: Path, fingerprint: str | None = None):
        self.path = Path(path)
        self.fingerprint = fingerprint

    def load(self, repair: bool = True) -> dict[int, dict]:
        """Finished orders → record. A torn last line is dropped (and, with ``repair``,
        cut from the file); a record of another configuration is an error."""
        if not self.path.exists():
            return {}
        raw = self.path.read_bytes()
        records: dict[int, dict] = {}
        good = 0
        for line in raw.splitlines(keepends=True):
            if not line.endswith(b"\n"):
                break  # torn write: the process died mid-line
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                raise DataFileError(f"{self.path}: line {len(records) + 1} is not a JSON record") from None
            if self.fingerprint and rec.get("fingerprint") != self.fingerprint:
                raise ConfigError(
                    f"{self.path} holds a sweep of another configuration (fingerprint {rec.get('fingerprint')}, "
                    f"this one {self.fingerprint}): give another output_dir"
                )
            records[int(rec["M"])] = rec
            good += len(line)
        if repair and good < len(raw):
            atomic_write_text(self.path, raw[:good].decode())
        return records

    def append(self, record: Mapping[str, Any]) -> None:
        """One line, one ``write`` call, then ``fsync``: a reader sees all of it or none."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        line = (json.dumps(record, separators=(",", ":")) + "\n").encode()
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, line)
            os.fsync(fd)
        finally:
            os.close(fd)


def fingerprint(robot: Robot, task: Task, search: SearchSpec, sweep: SweepSpec, seed: int) -> str:
    """What determines every order's result (the range aside, so a sweep can be extended)."""
    spec = {k: v for k, v in dataclasses.asdict(sweep).items() if k not in ("start", "stop", "step")}
    leaves = [np.asarray(x).tolist() for x in jax.tree_util.tree_leaves((robot, task))]
    text = json.dumps({"search": dataclasses.asdict(search), "sweep": spec, "seed": seed, "model": leaves}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


# ----------------------------------------------------------------------------- one order

_report_energy = jax.jit(ev.trajectory_energy)
_search_energy = jax.jit(ev.total_energy)
_motion = jax.jit(ev.motion)


def _boundary(problem: ev.Problem, z: jax.Array) -> float:
    return float(F.boundary_error(problem.family, z.reshape(3, -1), problem.q0[:3], problem.qf[:3]))


def method_for(search: SearchSpec, sweep: SweepSpec, M: int, warm: bool) -> SearchSpec:
    """The search of order M: the preset, or only its refinement above
    ``evolution_max_order`` (warm-started orders refine with ``warm_refine`` if given)."""
    cap = sweep.evolution_max_order
    if cap is None or M <= cap or not search.evolutionary:
        if warm and not search.evolutionary and sweep.warm_refine is not None:
            return dataclasses.replace(search, refine=sweep.warm_refine)
        return search
    refine = (sweep.warm_refine if warm else None) or search.refine
    if refine is None:
        raise ConfigError(f"sweep.evolution_max_order = {cap}: above it search.refine or sweep.warm_refine must say how to refine")
    return dataclasses.replace(search, strategy="none", refine=refine)


def sweep_order(
    robot: Robot,
    task: Task,
    search: SearchSpec,
    sweep: SweepSpec,
    M: int,
    seed: int,
    previous: tuple[int, np.ndarray] | None,
    label: str = "",
    layout: ev.PopulationLayout = ev.DEFAULT_LAYOUT,
) -> dict[str, Any]:
    """Optimise order M (from the previous order's optimum if given) and return its record."""
    t_start = time.perf_counter()
    bucket = sweep.bucket(M)
    problem = ev.make_problem(robot, task, M, bucket=bucket, samples=sweep.samples_for(M), layout=layout)
    report = ev.make_problem(robot, task, M, bucket=bucket, samples=sweep.common_samples, synthesis=problem.synthesis)
    q0, qf = problem.q0[:3], problem.qf[:3]
    K = problem.family.dim_per_joint
    warm = None
    if previous is not None:
        M_prev, z_prev = previous
        small = F.make_family(M_prev, float(task.duration), scale_power=problem.family.scale_power)
        warm = F.embed(small, problem.family, jnp.asarray(z_prev), q0, qf).reshape(-1)
        start = warm
    else:
        start = ev.poly345_start(robot, task, problem)
    method = method_for(search, sweep, M, warm is not None)
    restarts = sweep.evolution_restarts if method.evolutionary else 1
    runs = []  # independent seeds from the same start; the best is kept, every one is counted
    for r in range(restarts):
        z_r, info_r = run_method(method, problem, start, seed + 1000 * r, label=label)
        runs.append((float(_search_energy(problem, jnp.asarray(z_r))), r, z_r, info_r))
    _, _, z, info = min(runs, key=lambda run: run[:2])
    evaluations = sum(run[3]["evaluations"] for run in runs)
    times = {k: sum(run[3]["time"][k] for run in runs) for k in ("compile_s", "run_s")}
    candidates = {"search": jnp.asarray(z)}
    if warm is not None:
        candidates["warm_start"] = warm
    t0 = time.perf_counter()
    energies = {k: _report_energy(report, c) for k, c in candidates.items()}
    totals = {k: float(jnp.sum(e.total)) for k, e in energies.items()}
    chosen = min(totals, key=totals.get)
    z_best = candidates[chosen]
    jerk = jerk_summary(_motion(report, z_best).jerk, report.grid.weights)
    report_s = time.perf_counter() - t0
    wall = time.perf_counter() - t_start
    return {
        "M": M,
        "bucket": bucket,
        "samples": problem.grid.size,
        "report_samples": report.grid.size,
        "search": search.name,
        "strategy": method.resolved_strategy(problem.dim),
        "seed": seed,
        "warm_start": warm is not None,
        "sweep_warm_starts": sweep.warm_start,
        "started_from": previous[0] if previous is not None else "poly345",
        "chosen": chosen,
        "energy": _energy_record(jax.tree_util.tree_map(np.asarray, energies[chosen])),
        "search_energy": totals["search"],
        "jerk": jerk,
        "boundary_error": _boundary(report, z_best),
        "evaluations": evaluations,
        "generations": info["generations"],
        "restarts": restarts,
        "time": {
            "compile_s": times["compile_s"],
            "run_s": times["run_s"],
            "report_s": report_s,
            "wall_s": wall,
        },
        "z": pack(np.asarray(z_best), M, K),
    }


# ----------------------------------------------------------------------------- the jobs


def reference_energy(robot: Robot, task: Task, samples: int) -> float:
    """Total energy of the 3-4-5 law on a midpoint grid, J (the sweep's baseline)."""
    q0, qf = joint_boundary(robot, task)
    grid = ev.TimeGrid.midpoint(task.duration, samples)
    m = poly345(q0, qf, task.duration, grid.t)
    return float(jnp.sum(energy(robot, grid, m.q, m.qd, m.qdd, payload=task.payload).total))


def _specs(cfg: Any, order: int | None = None) -> tuple[Robot, Task, SearchSpec, SweepSpec, int]:
    """Robot, task, search, sweep and seed of a sweep config; ``order`` makes the sweep that
    one order (a multirun point)."""
    robot = robot_from_config(cfg.robot)
    task = task_from_config(cfg.task)
    joint_boundary(robot, task)
    search = SearchSpec.from_config(as_plain(cfg.search))
    sweep_cfg = dict(as_plain(cfg.get("sweep", {})))
    if order is not None:
        sweep_cfg.update(start=order, stop=order, step=1, warm_start=False)
    sweep = SweepSpec.from_config(sweep_cfg)
    return robot, task, search, sweep, int(cfg.get("seed", 0))


class _ETA:
    """Time left: seconds per unit of cost (samples × bucket size) as measured so far,
    separately for orders with an evolutionary stage and for refinement-only orders."""

    def __init__(self, search: SearchSpec, sweep: SweepSpec, todo: Sequence[int]):
        self.kind = {M: method_for(search, sweep, M, warm=sweep.warm_start).evolutionary for M in todo}
        self.cost = {M: float(sweep.samples_for(M) * (sweep.bucket(M) + 8)) for M in todo}
        self.left = {k: sum(c for M, c in self.cost.items() if self.kind[M] == k) for k in (True, False)}
        self.done = {True: [0.0, 0.0], False: [0.0, 0.0]}  # kind -> [cost, seconds]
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


def _clock(s: float | None) -> str:
    if s is None:
        return "?"
    m, s = divmod(round(s), 60)
    return f"{m // 60}:{m % 60:02d}:{s:02d}" if m >= 60 else f"{m}:{s:02d}"


def run(cfg: Any) -> dict[str, Any]:
    """The ``sweep`` job: every order of the range in one process, resumable."""
    robot, task, search, sweep, seed = _specs(cfg)
    out = output_directory(cfg)
    store = SweepStore(out / RESULTS_FILE, fingerprint(robot, task, search, sweep, seed))
    done = store.load()
    orders = sweep.orders()
    todo = [M for M in orders if M not in done]
    print(
        f"jaxpallet sweep: M = {sweep.start}..{sweep.stop} step {sweep.step} ({len(orders)} orders, {len(orders) - len(todo)} "
        f"already done), search {search.name}, warm starts {'on' if sweep.warm_start else 'off'}, "
        f"buckets {list(sweep.buckets)}, report grid {sweep.common_samples} samples; records in {store.path}",
        flush=True,
    )
    e345 = reference_energy(robot, task, sweep.common_samples)
    layout = layout_from_config(cfg)
    eta = _ETA(search, sweep, todo)
    for i, M in enumerate(todo, 1):
        previous = None
        if sweep.warm_start:
            lower = [k for k in done if k < M]
            if lower:
                k = max(lower)
                previous = (k, unpack(done[k]["z"], k))
        record = sweep_order(robot, task, search, sweep, M, seed, previous, label=f"M = {M}", layout=layout)
        record.update(fingerprint=store.fingerprint, energy_345=e345)
        store.append(record)
        done[M] = record
        elapsed, left = eta.update(M, record["time"]["wall_s"])
        e = record["energy"]["sum"]["total"]
        print(
            f"[{i:3d}/{len(todo)}] M = {M:3d}  E = {e:8.3f} J ({100 * (e / e345 - 1):+.1f}% vs 3-4-5)  "
            f"{record['time']['wall_s']:5.2f} s ({record['chosen']})  elapsed {_clock(elapsed)}  ETA {_clock(left)}",
            flush=True,
        )
    records = [done[M] for M in orders]
    summary = summarise(records, e345)
    write_report(out, {series_name(records[0]): records}, e345)
    print(summary_text(summary), flush=True)
    return summary


def run_point(cfg: Any) -> dict[str, Any]:
    """The ``sweep_point`` job: one order (``trajectory.M``), cold start, one record.

    For Hydra multiruns: ``-m job=sweep_point trajectory.M=range(3,601)``.
    """
    try:
        M = int(cfg.trajectory.M)
    except (TypeError, ValueError):
        M = None
    if M is None or M < 3 or M != cfg.trajectory.M:
        raise ConfigError(f"trajectory.M = {cfg.trajectory.get('M')!r} must be a whole number >= 3")
    robot, task, search, sweep, seed = _specs(cfg, order=M)
    out = output_directory(cfg)
    store = SweepStore(out / RESULTS_FILE, fingerprint(robot, task, search, sweep, seed))
    if M in store.load():
        print(f"M = {M}: already in {store.path}", flush=True)
        return store.load()[M]
    record = sweep_order(robot, task, search, sweep, M, seed, None, label=f"M = {M}", layout=layout_from_config(cfg))
    record.update(fingerprint=store.fingerprint, energy_345=reference_energy(robot, task, sweep.common_samples))
    store.append(record)
    print(f"M = {M}: E = {record['energy']['sum']['total']:.3f} J, {record['time']['wall_s']:.1f} s -> {store.path}", flush=True)
    return record


# ----------------------------------------------------------------------------- reports


def series_name(record: Mapping[str, Any]) -> str:
    """A sweep's label: its search preset and whether orders were warm-started."""
    return f"{record['search']} ({'warm' if record['sweep_warm_starts'] else 'cold'} starts)"


def gather(paths: Iterable[Path]) -> dict[str, list[dict]]:
    """All per-order records under the given files or folders, by series; within a series
    the best record of each order."""
    series: dict[str, dict[int, dict]] = {}
    files: list[Path] = []
    for p in map(Path, paths):
        if p.is_file():
            files.append(p)
        elif p.is_dir():
            files.extend(sorted(p.rglob(RESULTS_FILE)))
        else:
            raise DataFileError(f"{p}: no such file or folder")
    if not files:
        raise DataFileError(f"no {RESULTS_FILE} under {', '.join(map(str, paths))}")
    for f in files:
        for M, rec in SweepStore(f).load(repair=False).items():
            name = series_name(rec)
            old = series.setdefault(name, {}).get(M)
            if old is None or rec["energy"]["sum"]["total"] < old["energy"]["sum"]["total"]:
                series[name][M] = rec
    return {name: [recs[M] for M in sorted(recs)] for name, recs in series.items()}


def summarise(records: Sequence[Mapping[str, Any]], e345: float) -> dict[str, Any]:
    totals = np.array([r["energy"]["sum"]["total"] for r in records])
    Ms = [r["M"] for r in records]
    rises = np.diff(totals) / totals[:-1]
    i = int(np.argmin(totals))
    compile_s = sum(r["time"]["compile_s"] for r in records)
    wall_s = sum(r["time"]["wall_s"] for r in records)
    return {
        "orders": len(records),
        "first": Ms[0],
        "last": Ms[-1],
        "min_energy": float(totals[i]),
        "min_at": Ms[i],
        "min_reduction_pct": 100 * (1 - totals[i] / e345),
        "largest_rise_rel": float(rises.max()) if len(rises) else 0.0,
        "non_increasing": bool(np.all(rises <= 1e-6)) if len(rises) else True,
        "energy_345": e345,
        "wall_s": wall_s,
        "compile_s": compile_s,
        "compile_share": compile_s / wall_s if wall_s else 0.0,
        "evaluations": int(sum(r["evaluations"] for r in records)),
    }


def summary_text(s: Mapping[str, Any]) -> str:
    return (
        f"\n{s['orders']} orders, M = {s['first']}..{s['last']}: minimum {s['min_energy']:.3f} J at M = {s['min_at']} "
        f"({s['min_reduction_pct']:.1f}% below 3-4-5, {s['energy_345']:.2f} J); non-increasing: {s['non_increasing']} "
        f"(largest rise {s['largest_rise_rel']:.2e} relative); {s['evaluations']} evaluations; wall {_clock(s['wall_s'])}, "
        f"of which compiling {100 * s['compile_share']:.1f}%"
    )


TABLE_ORDERS = (3, 4, 5, 6, 8, 10, 12, 16, 20, 30, 50, 100, 150, 200, 300, 400, 500, 600)


def table(series: Mapping[str, Sequence[Mapping[str, Any]]], orders: Sequence[int] = TABLE_ORDERS) -> str:
    """Markdown: total energy per order (columns: series), then each series' summary."""
    names = list(series)
    by = {n: {r["M"]: r for r in recs} for n, recs in series.items()}
    present = sorted({M for n in names for M in by[n]})
    shown = [M for M in present if M in orders] or present[:20]
    lines = ["| M | " + " | ".join(f"{n}: total J" for n in names) + " |", "|---:|" + "---:|" * len(names)]
    for M in shown:
        cells = [f"{by[n][M]['energy']['sum']['total']:.2f}" if M in by[n] else "" for n in names]
        lines.append(f"| {M} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_csv(path: Path, series: Mapping[str, Sequence[Mapping[str, Any]]]) -> None:
    rows = ["series,M,total_J,dissipation_J,mechanical_J,copper_J,friction_J,peak_jerk_max,rms_jerk_max,evaluations,wall_s,compile_s"]
    for name, recs in series.items():
        for r in recs:
            s = r["energy"]["sum"]
            rows.append(
                f'"{name}",{r["M"]},{s["total"]:.6f},{s["dissipation"]:.6f},{s["mechanical"]:.6f},{s["copper"]:.6f},'
                f"{s['friction']:.6f},{max(r['jerk']['peak']):.6g},{max(r['jerk']['rms']):.6g},{r['evaluations']},"
                f"{r['time']['wall_s']:.3f},{r['time']['compile_s']:.3f}"
            )
    atomic_write_text(path, "\n".join(rows) + "\n")


def figure18(path: Path, series: Mapping[str, Sequence[Mapping[str, Any]]], e345: float | None) -> Path:
    """Figure 18 redrawn: total energy, dissipation and peak jerk against M."""
    plt = pyplot()

    fig, axes = plt.subplots(3, 1, figsize=(8, 9.5), sharex=True)
    for name, recs in series.items():
        M = [r["M"] for r in recs]
        axes[0].plot(M, [r["energy"]["sum"]["total"] for r in recs], lw=1.2, label=name)
        axes[1].plot(M, [r["energy"]["sum"]["dissipation"] for r in recs], lw=1.2, label=name)
        axes[2].semilogy(M, [max(r["jerk"]["peak"]) for r in recs], lw=1.0, label=name)
    if e345 is not None:
        axes[0].axhline(e345, color="k", ls="--", lw=1, label=f"3-4-5 ({e345:.1f} J)")
    axes[0].plot(*FIGURE_18_MINIMUM, "kx", ms=8, label=f"paper's GA minimum ({FIGURE_18_MINIMUM[1]} J at M = {FIGURE_18_MINIMUM[0]})")
    axes[0].set(ylabel="total energy W_S (J)", title="Energy against truncation order (cf. paper Figure 18)")
    axes[1].set(ylabel="dissipation energy (J)")
    axes[2].set(ylabel="peak |jerk| over joints (rad/s³)", xlabel="truncation order M")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    return save_figure(fig, path)


def write_report(out: Path, series: Mapping[str, Sequence[Mapping[str, Any]]], e345: float | None) -> None:
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "sweep_table.md", table(series) + "\n")
    write_csv(out / "sweep_table.csv", series)
    figure18(out / "figure18.png", series, e345)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m jaxpallet.sweep report DIR_OR_FILE ... [--out DIR]``."""
    from jaxpallet.app import exit_on_error

    ap = argparse.ArgumentParser(prog="python -m jaxpallet.sweep", description="Gather sweep records into one table and Figure 18.")
    sub = ap.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("report", help="gather sweep.jsonl files (a sweep folder, a multirun folder, or files)")
    rep.add_argument("paths", nargs="+", type=Path)
    rep.add_argument("--out", type=Path, default=None, help="where to write figure18.png and the tables (default: the first path)")
    args = ap.parse_args(argv)

    def report() -> None:
        series = gather(args.paths)
        out = args.out or (args.paths[0] if args.paths[0].is_dir() else args.paths[0].parent)
        e345 = next(iter(series.values()))[0].get("energy_345")
        write_report(out, series, e345)
        print(table(series))
        for name, recs in series.items():
            print(f"{name}:{summary_text(summarise(recs, e345))}")
        print(f"wrote {out / 'figure18.png'}, {out / 'sweep_table.md'}, {out / 'sweep_table.csv'}", file=sys.stderr)

    return exit_on_error(report)


if __name__ == "__main__":
    raise SystemExit(main())
