"""The sweep jobs: ``sweep`` (every order in one process), ``sweep_point`` (one order, for
Hydra multiruns) and ``sweep_report`` (gather records into one table and Figure 18)."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path
from typing import Any

from jaxpallet.errors import ConfigError
from jaxpallet.jobs.common import Setup, layout_from_config, load_setup, output_directory, say
from jaxpallet.model.baseline import polynomial_baseline
from jaxpallet.model.drive import EnergySpec
from jaxpallet.model.limits import LimitsSpec, limits_from_config
from jaxpallet.motion.fourier import ORDER
from jaxpallet.plan.runs import check_seed
from jaxpallet.records import SweepRecord
from jaxpallet.report import sweep as report
from jaxpallet.search.evolution import SearchSpec
from jaxpallet.spec import check_value, from_config, plain
from jaxpallet.studies.sweep import RESULTS_FILE, SweepSpec, propose_records, regap, run_chain, sweep_order, sweep_store


def _specs(cfg: Any, order: int | None = None) -> tuple[Setup, SearchSpec, SweepSpec, int, LimitsSpec, EnergySpec]:
    """Setup, search, sweep, seed, limits and energy accounting of a sweep config; ``order``
    makes the sweep that one order, cold-started (a multirun point)."""
    setup = load_setup(cfg)
    search = from_config(SearchSpec, cfg.search, "search")
    sweep_cfg = dict(plain(cfg.get("sweep", {})))
    if order is not None:
        sweep_cfg.update(start=order, stop=order, step=1, warm_start=False)
    sweep = from_config(SweepSpec, sweep_cfg, "sweep")
    energy = from_config(EnergySpec, cfg.get("energy"), "energy")
    return setup, search, sweep, check_seed(cfg.get("seed", 0)), limits_from_config(cfg.get("limits")), energy


def run(cfg: Any) -> dict[str, Any]:
    """The ``sweep`` job: every order of the range in one process, resumable."""
    setup, search, sweep, seed, limits, energy = _specs(cfg)
    robot, task = setup.robot, setup.task
    out = output_directory(cfg)
    store = sweep_store(out / RESULTS_FILE, robot, task, search, sweep, seed, limits, energy)
    e345 = polynomial_baseline(robot, task, sweep.common_samples).total
    layout = layout_from_config(cfg)
    records = run_chain(robot, task, search, sweep, seed, store, e345, layout=layout, say=say, limits=limits, energy=energy)
    lowered = propose_records(records, robot, task, limits, energy)
    if lowered:
        say(f"lowered the best-known energies at M = {', '.join(map(str, lowered))}")
    records = regap(records, robot, task, limits, energy)
    summary = report.summarise(records, e345)
    report.write_report(out, {report.series_name(records[0]): records}, e345)
    say(report.summary_text(summary))
    return summary


def run_point(cfg: Any) -> SweepRecord:
    """The ``sweep_point`` job: one order (``trajectory.M``), cold start, one record.

    For Hydra multiruns: ``-m experiment=sweep_point 'trajectory.M=range(3,601)'``.
    """
    M = check_value("trajectory.M", cfg.trajectory.get("M"), ORDER)
    setup, search, sweep, seed, limits, energy = _specs(cfg, order=M)
    robot, task = setup.robot, setup.task
    out = output_directory(cfg)
    store = sweep_store(out / RESULTS_FILE, robot, task, search, sweep, seed, limits, energy)
    done = store.load()
    if M in done:
        say(f"M = {M}: already in {store.path}")
        return done[M]
    layout = layout_from_config(cfg)
    record = sweep_order(robot, task, search, sweep, M, seed, None, label=f"M = {M}", layout=layout, limits=limits, energy=energy)
    record = dataclasses.replace(
        record, fingerprint=store.fingerprint, energy_345=polynomial_baseline(robot, task, sweep.common_samples).total
    )
    store.append(record)
    say(f"M = {M}: E = {record.total:.3f} J, {record.run.time.wall_s:.1f} s -> {store.path}")
    return record


def _regapped(cfg: Any, series: dict[str, list[SweepRecord]]) -> dict[str, list[SweepRecord]]:
    """Each series' gaps against the best-known table as it is now, for the config's task
    (a series of another task, told by its 3-4-5 energy, keeps the gaps it was written
    with); the limits are those its records were searched under."""
    setup = load_setup(cfg)
    e345 = polynomial_baseline(setup.robot, setup.task, next(iter(series.values()))[0].report_samples).total
    out = {}
    for name, recs in series.items():
        if recs[0].energy_345 is None or abs(recs[0].energy_345 - e345) > 1e-6 * e345:
            out[name] = recs
            continue
        limits = from_config(LimitsSpec, dict(recs[0].run.limits.spec), "limits")
        out[name] = regap(recs, setup.robot, setup.task, limits, EnergySpec())
    return out


def run_report(cfg: Any) -> dict[str, Any]:
    """The ``sweep_report`` job: gather ``sweep_report.paths`` (sweep folders, multirun
    folders or sweep.jsonl files) into one table and Figure 18, written to
    ``sweep_report.out`` (default: the first path's folder)."""
    rcfg = plain(cfg.get("sweep_report") or {})
    paths = rcfg.get("paths") or []
    if isinstance(paths, str):
        paths = [paths]
    if not paths:
        raise ConfigError("sweep_report.paths is empty: give sweep folders, multirun folders or sweep.jsonl files")
    paths = [Path(str(p)) for p in paths]
    series = report.gather(paths)
    out = Path(str(rcfg["out"])) if rcfg.get("out") else (paths[0] if paths[0].is_dir() else paths[0].parent)
    e345 = next(iter(series.values()))[0].energy_345
    series = _regapped(cfg, series)
    report.write_report(out, series, e345)
    say(report.table(series))
    summaries = {}
    for name, recs in series.items():
        summaries[name] = report.summarise(recs, e345)
        say(f"{name}:{report.summary_text(summaries[name])}")
    print(f"wrote {out / 'figure18.png'}, {out / 'sweep_table.md'}, {out / 'sweep_table.csv'}", file=sys.stderr)
    return summaries
