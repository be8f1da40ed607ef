"""The ``time_energy`` job: the least energy of one move against its duration (``experiment=time_energy``)."""

from __future__ import annotations

import sys
from typing import Any

from jaxpallet.errors import ConfigError
from jaxpallet.jobs.common import load_setup, output_directory, say
from jaxpallet.model.drive import EnergySpec
from jaxpallet.model.limits import limits_from_config
from jaxpallet.plan.runs import make_plan
from jaxpallet.report import time_energy as report
from jaxpallet.spec import from_config, plain
from jaxpallet.studies.time_energy import TimeEnergy, TimeEnergySpec, time_energy


def run(cfg: Any) -> TimeEnergy:
    """Find T_min, optimise every duration up to span x T_min, write time_energy.csv/.json and the figure."""
    setup = load_setup(cfg)
    spec = from_config(TimeEnergySpec, cfg.get("time_energy"), "time_energy")
    energy = from_config(EnergySpec, cfg.get("energy"), "energy")
    plan = make_plan(
        "time_energy", plain(cfg.trajectory), plain(cfg.search), cfg.get("seed", 0), limits_from_config(cfg.get("limits")), energy
    )
    if plan.polynomial:
        raise ConfigError("experiment=time_energy optimises a Fourier law: trajectory.law must be fourier")
    out = output_directory(cfg)
    out.mkdir(parents=True, exist_ok=True)
    say(f"jaxpallet time-energy: task {setup.task.name}, M = {plan.M}, search {plan.search.name}, output in {out}")
    result = time_energy(plan, setup.robot, setup.task, spec, progress=say)
    files = report.write(out, result, {"task": setup.task.name, "M": plan.M, "search": plan.search.name})
    if cfg.get("figures", True):
        files.append(report.figure(out, result))
    say(f"\nshortest duration within the limits: T_min = {result.T_min_s:.4f} s (the speed bound alone: {result.speed_bound_s:.4f} s)")
    say(report.table(report.rows_of(result)))
    print(f"wrote {', '.join(str(p) for p in files)}", file=sys.stderr, flush=True)
    return result
