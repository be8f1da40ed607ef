"""An anchor's answer from the truncation of higher orders' held answers (the pass down's
refinement from each): python trunc_from.py none <sweep.jsonl> 16 20 50 64"""

import dataclasses
import sys

from probe_common import decode, sweep_setup

from jaxpallet.search.method import run_method
from jaxpallet.search.objective import total_energy
from jaxpallet.studies import sweep as sw

run, search, spec, seed, limits, task, last = sweep_setup(sys.argv[1], sys.argv[2])
how = dataclasses.replace(search, strategy="none", refine=spec.descend_refine, portfolio=None).quiet()
for M in [int(a) for a in sys.argv[3:]]:
    problem, report = run.problems(M)
    held = float(total_energy(report, sw._warm_start(problem, task, (M, decode(last[M]["z"])), limits)))
    out = [f"M={M} held {held:.3f}"]
    for k in (M + d for d in (1, 2, 3, 4, 6, 8, 12, 16)):
        if k not in last:
            continue
        z = sw._warm_start(problem, task, (k, decode(last[k]["z"])), limits)
        e = float(total_energy(report, run_method(how, problem, z, seed).z))
        out.append(f"{k}({last[k]['energy']['sum']['total']:.1f}): {float(total_energy(report, z)):.1f}->{e:.3f}")
    print("  ".join(out), flush=True)
