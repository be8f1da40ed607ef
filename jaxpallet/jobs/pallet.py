"""The ``pallet`` job: plan every transfer of a pallet pattern (``experiment=pallet``)."""

from __future__ import annotations

import dataclasses
import sys
from typing import Any

from jaxpallet.cell.pallet import PalletPlan, better_of, plan_pallet
from jaxpallet.cell.transfers import PlanningSpec
from jaxpallet.errors import ConfigError
from jaxpallet.jobs import background
from jaxpallet.jobs.common import output_directory, say, write_view
from jaxpallet.model.drive import EnergySpec
from jaxpallet.model.geometry import CellSpec
from jaxpallet.model.limits import limits_from_config
from jaxpallet.model.load import robot_from_config
from jaxpallet.model.pallet import PalletSpec
from jaxpallet.plan.runs import make_plan
from jaxpallet.report import pallet as report
from jaxpallet.report import view as view_report
from jaxpallet.spec import from_config, plain


def run(cfg: Any) -> PalletPlan:
    """Plan the pallet of ``cfg.pallet``; write moves.csv, pallet.json and the figures.

    With ``planning.first`` (experiment=pallet): the first answer (no full search) is
    planned into ``<out>/first/`` and written, then improved by the planning's own settings
    (``planning.background``: in a process of its own, :mod:`jaxpallet.jobs.background`;
    else here), each move keeping the better of its two answers, and written again."""
    robot = robot_from_config(cfg.robot)
    spec = from_config(PalletSpec, cfg.get("pallet"), "pallet")
    planning = from_config(PlanningSpec, cfg.get("planning"), "planning")
    energy = from_config(EnergySpec, cfg.get("energy"), "energy")
    cell = None if cfg.get("cell") is None else from_config(CellSpec, cfg.get("cell"), "cell")
    plan = make_plan("pallet", plain(cfg.trajectory), plain(cfg.search), cfg.get("seed", 0), limits_from_config(cfg.get("limits")), energy)
    if plan.polynomial:
        raise ConfigError("experiment=pallet plans Fourier transfers: trajectory.law must be fourier")
    out = output_directory(cfg)
    out.mkdir(parents=True, exist_ok=True)
    improving = bool(cfg.get("improving", False))  # (the background pass of a first answer)
    say(f"jaxpallet pallet: {spec.name}, search {plan.search.name}, output in {out}" + (" (the improvement)" if improving else ""))
    as_data = lambda spec_: {k: plain(v) if not hasattr(v, "tolist") else v.tolist() for k, v in dataclasses.asdict(spec_).items()}
    meta = {
        "pallet": as_data(spec),
        "M": plan.M,
        "search": plan.search.name,
        "planning": dataclasses.asdict(planning),
        "limits": dataclasses.asdict(plan.limits),
        "cell": None if cell is None else as_data(cell),
        "robot": robot.name,
    }
    plan_in = lambda folder, how: plan_pallet(plan, robot, spec, folder, planning=how, progress=say, cell=cell)
    if planning.first is None or spec.retime != "none":
        if planning.first is not None:
            say("[pallet] re-timed: no first answer, every transfer by the planning's own settings")
        result = plan_in(out, planning.improvement)
        _report(cfg, out, robot, spec, result, {**meta, "stage": "planned"})
        return result
    try:
        first = plan_in(out / "first", planning.first_pass)
        if not improving:
            stage = "first answer, the improvement running in the background" if planning.background else "first answer"
            _report(cfg, out, robot, spec, first, {**meta, "stage": stage}, "the first answer")
        if planning.background and not improving:
            pid = background.start(cfg, out, say)
            say(f"[pallet] the first answer is written; improving it in the background (pid {pid}): moves.csv and "
                f"pallet.json are written again when it ends (its log: {background.folder(out) / 'log.txt'})")  # fmt: skip
            return first
        result, kept = better_of(first, plan_in(out, planning.improvement))
        said = f"improved: {len(kept)} lower than the first answer"
        _report(cfg, out, robot, spec, result, {**meta, "stage": "improved", "improved": kept}, said)
    except Exception as exc:
        if improving:
            background.finish(out, f"{type(exc).__name__}: {exc}")
        raise
    if improving:
        background.finish(out)
    return result


def _report(cfg: Any, out, robot, spec: PalletSpec, result: PalletPlan, meta: dict, what: str = "") -> None:
    """Write the pallet's files (moves.csv, pallet.json, the figures and view.html) and print its totals."""
    rows, t, files = report.write(out, result, meta)
    if cfg.get("figures", True):
        files += report.figures(out, rows, spec, result, robot)
    moves = [(m.transfer, m.optimum, m.z) for m in result.moves]
    page = write_view(cfg, lambda: view_report.pallet_page(out, robot, spec, moves, rows))
    files += [] if page is None else [page]
    say("")
    say(report.summary(t))
    broken = f"{len(t['infeasible'])} transfers break a limit: " + "; ".join(t["infeasible"])
    feasible = "every transfer within the limits" if t["feasible"] else broken
    said = f" ({what})" if what else ""
    say(f"\n{t['cases']} cases, {t['transfers']} transfers{said}: {feasible}; planned in {result.planning_s:.1f} s")
    print(f"wrote {', '.join(str(p) for p in files)}", file=sys.stderr, flush=True)
