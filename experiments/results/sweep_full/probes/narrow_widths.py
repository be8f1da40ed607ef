"""The anchors' refinement with narrower final widths, from an order's held answer (the sweep's
sweep.jsonl; limits none or default): python narrow_widths.py none <sweep.jsonl> 16 20 50 64"""

import dataclasses
import sys
import time

from probe_common import decode, sweep_setup

from jaxpallet.search.method import run_method
from jaxpallet.search.objective import total_energy
from jaxpallet.studies import sweep as sw

run, search, spec, seed, limits, task, last = sweep_setup(sys.argv[1], sys.argv[2])
for M in [int(a) for a in sys.argv[3:]]:
    problem, report = run.problems(M)
    z = sw._warm_start(problem, task, (M, decode(last[M]["z"])), limits)
    out = [f"M={M} held {float(total_energy(report, z)):.3f}"]
    for ws in ((0.01, 0.003, 0.001), (0.003, 0.001, 0.0003), (0.2, 0.05, 0.01, 0.003, 0.001)):
        ref = dataclasses.replace(spec.anchor_refine, sign_widths=ws, abs_widths=ws)
        how = dataclasses.replace(search, strategy="none", refine=ref, portfolio=None).quiet()
        t0 = time.time()
        res = run_method(how, problem, z, seed)
        out.append(f"{ws}: {float(total_energy(report, res.z)):.3f} ({time.time() - t0:.0f}s)")
    print(", ".join(out), flush=True)
