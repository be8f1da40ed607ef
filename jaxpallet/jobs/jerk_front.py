"""The ``jerk_front`` job: the energy-jerk front at one order M (``experiment=jerk_front``)."""

from __future__ import annotations

import dataclasses
import sys
from typing import Any

from jaxpallet.io.stores import RunStore
from jaxpallet.jobs.common import load_setup, output_directory, say
from jaxpallet.model.limits import limits_from_config
from jaxpallet.plan.execute import execute
from jaxpallet.plan.runs import check_seed, run_plan
from jaxpallet.report import front as report
from jaxpallet.search.evolution import SearchSpec
from jaxpallet.spec import from_config
from jaxpallet.studies.front import FrontSpec, front_plans, run_front


def run(cfg: Any) -> dict[str, Any]:
    """Optimise every bound in turn, printing a row as each finishes; write the front's files."""
    setup = load_setup(cfg)
    robot, task = setup.robot, setup.task
    front = from_config(FrontSpec, cfg.get("jerk_front"), "jerk_front")
    search = from_config(SearchSpec, cfg.search, "search")
    limits = limits_from_config(cfg.get("limits"))
    plans = front_plans(front, search, limits, check_seed(cfg.get("seed", 0)))
    out = output_directory(cfg)
    samples = plans[0].samples
    baselines = {}
    for law, name in (("poly345", "3-4-5"), ("poly4567", "4-5-6-7")):
        plan = run_plan(name=name, law=law, samples=samples, limits=limits)
        rec = execute(plan, robot, task)[0]
        baselines[name] = {"total_J": rec.total, "jerk_ratio": max(rec.limits.jerk_vs_345), "feasible": rec.feasible}
    e345 = baselines["3-4-5"]["total_J"]
    say(
        f"jaxpallet jerk front: M = {front.M}, bounds {list(front.bounds)} x the 3-4-5 law's peak jerk; 3-4-5 {e345:.2f} J; output in {out}"
    )
    say(report.HEADER)
    say("|---|---:|---:|---:|---|---:|---|---:|")
    records = run_front(robot, task, plans, RunStore(out), lambda record: say(report.row_markdown(report.front_rows([record], e345)[0])))
    rows = report.front_rows(records, e345)
    meta = {"M": front.M, "task": task.name, "limits": dataclasses.asdict(limits), "search": dataclasses.asdict(search)}
    report.write(out, rows, baselines, meta)
    print(f"\nwrote {out / 'front.json'}, {out / 'front.csv'}, {out / 'jerk_front.png'}", file=sys.stderr, flush=True)
    return {"rows": rows, "baselines": baselines}
