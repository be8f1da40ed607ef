"""The deep preset from the 3-4-5 path at an order, on its own grid (300 samples), on the
sweep's grid of the order and on 1000 samples, exact energy on 4800 samples:
python deep_grid.py none <sweep.jsonl> 20 50 [--fine]"""

import dataclasses
import sys
import time

from probe_common import sweep_setup

from jaxpallet.search.method import run_method
from jaxpallet.search.objective import total_energy
from jaxpallet.studies import sweep as sw

run, search, spec, seed, limits, task, last = sweep_setup(sys.argv[1], sys.argv[2])
deep = spec.deep_search
fine = "--fine" in sys.argv
for M in [int(a) for a in sys.argv[3:] if a != "--fine"]:
    problem, report = run.problems(M)
    z0 = sw._cold_start(run.robot, task, problem, search)
    out = [f"M={M} held {last[M]['energy']['sum']['total']:.3f} (grid {problem.grid.size})"]
    own = dataclasses.replace(deep, min_samples=None)
    plans = [("deep, 300 samples", deep, problem), ("deep, the sweep's grid", own, problem)]
    if fine:  # only the 1000-sample run
        plans = [
            (
                "deep, 1000 samples",
                own,
                sw.SweepRun(run.robot, task, search, dataclasses.replace(spec, min_samples=1000), seed, limits=limits).problems(M)[0],
            )
        ]
    for name, how, on in plans:
        t0 = time.time()
        res = run_method(how.quiet(), on, z0, seed)
        out.append(f"{name}: {float(total_energy(report, res.z)):.3f} ({time.time() - t0:.0f} s)")
    print("  ".join(out), flush=True)
