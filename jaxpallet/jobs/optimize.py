"""The ``optimize`` job: run and compare motion laws on one task, in one output folder.

Each run is :func:`jaxpallet.optimize` (so the command line and the Python API can never
differ) and its record is kept in ``<output>/runs/`` (:class:`~jaxpallet.io.records.RunStore`)
with a fingerprint of everything that determines it; a rerun into the same folder
(``hydra.run.dir=...`` or ``output_dir=...``) reuses matching records, so an interrupted
job resumes with the run it was in. Then results.json, the tables and the figures are
written from all records.
"""

from __future__ import annotations

import sys
from typing import Any

from jaxpallet.io.records import RunStore
from jaxpallet.jobs.common import layout_from_config, load_setup, output_directory, say
from jaxpallet.motion import fourier as F
from jaxpallet.plan.api import optimize
from jaxpallet.plan.execute import execute
from jaxpallet.plan.runs import RunPlan, plan_fingerprint, plan_runs
from jaxpallet.report import optimize as report
from jaxpallet.report.paper import is_paper_task


def _run(plan: RunPlan, setup, layout, label: str):
    """One plan through the Python API."""
    return optimize(
        setup.robot,
        setup.task,
        law=plan.law,
        M=plan.M,
        search=plan.search,
        limits=plan.limits,
        seed=plan.seed,
        samples=plan.samples,
        progress=True,
        name=plan.name,
        energy=plan.energy,
        synthesis=plan.synthesis,
        scale_power=plan.scale_power,
        layout=layout,
        label=label,
    )


def run(cfg: Any) -> dict[str, Any]:
    """Run every planned run (resuming finished ones), then write results and reports."""
    setup = load_setup(cfg)
    robot, task = setup.robot, setup.task
    plans = plan_runs(cfg)
    layout = layout_from_config(cfg)
    out = output_directory(cfg)
    store = RunStore(out)
    accounting = plans[0].energy.accounting
    outputs = []
    say(f"jaxpallet: {len(plans)} run(s) on task '{task.name}', output in {out}")
    for i, plan in enumerate(plans, 1):
        fp = plan_fingerprint(plan, robot, task)
        label = f"[{i}/{len(plans)}] {plan.name}"
        cached = store.load(plan.name, fp, with_z=plan.law == "fourier") if cfg.get("resume", True) else None
        if cached is not None:
            record, z = cached
            output, _ = execute(plan, robot, task, z=z, layout=layout)  # re-evaluates z: the figures need the series
            output.record = record  # the record as first computed (times included)
            say(f"{label}: resumed from {store.paths(plan.name)[0]}")
        else:
            if plan.law == "fourier":
                dims = 3 * F.n_free(plan.M, plan.limits.zero_jerk)
                strategy = plan.search.resolved_strategy(dims)
                say(f"{label}: Fourier M = {plan.M}, {dims} free values, {plan.samples} samples, {strategy}")
            result = _run(plan, setup, layout, label)
            store.save(plan.name, fp, result.record, result.z)
            output = result
        outputs.append(output)
        r = output.record
        extra = ""
        if plan.law == "fourier":
            t = r["time"]
            extra = f", {r['evaluations']} evaluations, compile {t['compile_s']:.1f} s, run {t['run_s']:.1f} s"
        feasible = (
            "" if "limits" not in r else ("; feasible" if r["limits"]["feasible"] else f"; INFEASIBLE ({r['limits']['worst']['limit']})")
        )
        e = r["energy"]["sum"]
        bus = r["drive"]["shared_bus"]
        say(f"{label}: total {e['total']:.2f} J, dissipation {e['dissipation']:.2f} J, shared bus {bus:.2f} J{extra}{feasible}")
    results = report.write_all(
        out,
        cfg,
        robot,
        task,
        outputs,
        baseline=str(cfg.get("baseline", "3-4-5")),
        figures=bool(cfg.get("figures", True)),
        accounting=accounting,
    )
    say(report.table16_markdown(results, paper_rows=is_paper_task(task)))
    print(f"\nwrote {out / 'results.json'}", file=sys.stderr, flush=True)
    return results
