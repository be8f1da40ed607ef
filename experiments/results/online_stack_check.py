"""The online planner with obstacles= on the default pallet's 40 loaded transfers, each with its
partly built stack (Planner defaults, deadline 150 ms), with the code of the checkout on PYTHONPATH:

    cd / && PYTHONPATH=<checkout> <checkout>/.venv/bin/python <this file>

(online_stack_before_after.txt: 9edf273 and the change after it)."""

import time

import numpy as np

import jaxpallet as jp
from jaxpallet.cli import compose_config
from jaxpallet.model.geometry import CellSpec
from jaxpallet.spec import from_config

robot = jp.load_robot()
cfg = compose_config(["experiment=pallet"])
spec = from_config(jp.PalletSpec, cfg.get("pallet"), "pallet")
st = [m for m in jp.transfers(robot, spec, from_config(CellSpec, cfg.get("cell"), "cell"))[0] if m.leg == "loaded"]
pl = jp.Planner(robot, M=8, atlas="default")
pl.plan(st[0].task.start, st[0].task.end, payload=float(st[0].task.payload), obstacles=st[0].cell)
w, bad, clear_bad = [], 0, 0
for m in st:
    t = time.perf_counter()
    r = pl.plan(m.task.start, m.task.end, payload=float(m.task.payload), duration=3.0, name=m.key, obstacles=m.cell)
    w.append(time.perf_counter() - t)
    bad += not r.feasible
    c = r.record.limits.limits.get("clearance")
    clear_bad += c.ratio[0] > 1 + r.record.limits.tolerance
w = 1e3 * np.array(w)
print(
    f"40 loaded transfers with their stacks: median {np.median(w):.1f} ms, p95 {np.percentile(w, 95):.1f}, max {w.max():.0f}, "
    f"over 150 ms {int(np.sum(w > 150))}; outside the limits {bad}, inside the 5 cm margin {clear_bad}"
)
