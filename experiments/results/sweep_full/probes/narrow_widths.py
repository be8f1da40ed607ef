"""The anchors' refinement with narrower final widths, from an order's held answer (the sweep's
sweep.jsonl; limits none or default): python narrow_widths.py none <sweep.jsonl> 16 20 50 64"""

import base64
import dataclasses
import json
import sys
import time

import numpy as np

import jaxpallet as jp
from jaxpallet.cli import compose_config
from jaxpallet.jobs.sweep import _specs
from jaxpallet.search.method import run_method
from jaxpallet.search.objective import total_energy
from jaxpallet.studies import sweep as sw

robot = jp.load_robot()
task = jp.load_task("paper")
lim = sys.argv[1]
cfg = compose_config(["experiment=sweep_m", f"limits={lim}"])
setup, search, spec, seed, limits, energy = _specs(cfg)
run = sw.SweepRun(robot, task, search, spec, seed, limits=limits, energy=energy)
last = {}
for line in open(sys.argv[2]):
    r = json.loads(line)
    last[r["M"]] = r
dec = lambda s: np.frombuffer(base64.b64decode(s), dtype="<f8").reshape(3, -1).copy()
for M in [int(a) for a in sys.argv[3:]]:
    problem, report = run.problems(M)
    z = sw._warm_start(problem, task, (M, dec(last[M]["z"])), limits)
    out = [f"M={M} held {float(total_energy(report, z)):.3f}"]
    for ws in ((0.01, 0.003, 0.001), (0.003, 0.001, 0.0003), (0.2, 0.05, 0.01, 0.003, 0.001)):
        ref = dataclasses.replace(spec.anchor_refine, sign_widths=ws, abs_widths=ws)
        how = dataclasses.replace(search, strategy="none", refine=ref, portfolio=None).quiet()
        t0 = time.time()
        res = run_method(how, problem, z, seed)
        out.append(f"{ws}: {float(total_energy(report, res.z)):.3f} ({time.time() - t0:.0f}s)")
    print(", ".join(out), flush=True)
