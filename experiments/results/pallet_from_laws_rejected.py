"""Which cheap continuation from the polynomial paths finds the full search's basin for the
pallet's moves the warm-start rule rejected? (pallet_from_laws_rejected.txt beside it)

    .venv/bin/python experiments/results/pallet_from_laws_rejected.py ["A 8x300 m60" | "B 16x300 m200"]
"""

import dataclasses
import sys
import time

import numpy as np

from jaxpallet.cell.serve import LAWS, serve_calls
from jaxpallet.cell.transfers import STRATEGY, PlanningSpec, WarmMoves, planning_atlases
from jaxpallet.cli import compose_config
from jaxpallet.model.drive import EnergySpec
from jaxpallet.model.geometry import CellSpec
from jaxpallet.model.limits import limits_from_config
from jaxpallet.model.load import robot_from_config
from jaxpallet.model.pallet import PalletSpec, transfers
from jaxpallet.plan.runs import make_plan
from jaxpallet.search.refine import RefineSpec
from jaxpallet.spec import from_config, plain

cfg = compose_config(["experiment=pallet"])
robot = robot_from_config(cfg.robot)
spec = from_config(PalletSpec, cfg.get("pallet"), "pallet")
planning = from_config(PlanningSpec, cfg.get("planning"), "planning")
cell = from_config(CellSpec, cfg.get("cell"), "cell")
plan = make_plan("pallet", plain(cfg.trajectory), plain(cfg.search), 0, limits_from_config(cfg.get("limits")), EnergySpec())
moves, _ = transfers(robot, spec, cell)
full = {
    "L01-C05-loaded": 1093.87,
    "L03-C02-loaded": 1328.757,
    "L03-C06-loaded": 1044.333,
    "L04-C05-loaded": 1564.622,
    "L04-C07-loaded": 1498.505,
    "L05-C02-loaded": 1650.407,
    "L05-C03-loaded": 1577.968,
    "L05-C06-loaded": 1366.19,
    "L05-C07-loaded": 1332.2,
}
sel = [m for m in moves if m.key in full]
wm = WarmMoves(robot, plan, planning_atlases(planning), planning)


def geo(a, b, n):
    return tuple(float(x) for x in np.geomspace(a, b, n))


specs = {
    "A 8x300 m60": RefineSpec(sign_widths=geo(100, 0.01, 8), abs_widths=geo(100, 0.01, 8), iterations=300, memory=60, tolerance=1e-10),
    "B 16x300 m200": RefineSpec(sign_widths=geo(100, 0.01, 16), abs_widths=geo(100, 0.01, 16), iterations=300, memory=200, tolerance=1e-10),
    "C 8x600 m200": RefineSpec(sign_widths=geo(100, 0.01, 8), abs_widths=geo(100, 0.01, 8), iterations=600, memory=200, tolerance=1e-10),
}
only = sys.argv[1:] or list(specs)
for name in only:
    rs = specs[name]
    calls = []
    for m in sel:
        c = wm.call(m, [])
        k = [i for i, s in enumerate(c.sources) if s in LAWS]
        calls.append(dataclasses.replace(c, starts=c.starts[k], sources=tuple(c.sources[i] for i in k)))
    t0 = time.perf_counter()
    served = serve_calls(robot, calls, rs, 2, planning.accept, STRATEGY, None)
    dt = time.perf_counter() - t0
    gaps = []
    for m, s in zip(sel, served, strict=True):
        e = s.record.total
        gaps.append(100 * (e / full[m.key] - 1))
        ok = s.record.feasible
        print(f"  {name} {m.key}: {e:.3f} J vs full {full[m.key]:.3f} ({gaps[-1]:+.3f}%) feasible {ok} from {s.answer.source}", flush=True)
    print(f"{name}: {dt:.1f} s for {len(sel)} moves; gaps median {np.median(gaps):+.3f}% worst {max(gaps):+.3f}%", flush=True)
