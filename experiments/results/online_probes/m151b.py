"""Three refinements at the move from the interpolation and the corners (README section 3)."""

import sys

import numpy as np
from probe_common import atlas, move, nodes, refinement, robot

import jaxpallet as jp
from jaxpallet.cell.atlas import move_task, optimize_from
from jaxpallet.model.limits import DEFAULT

wide = (1.0, 0.2, 0.05, 0.01)
specs = {k: refinement(k) for k in ("online", "atlas_fill")} | {"online4": refinement("online", sign_widths=wide, abs_widths=wide)}
for i in [int(a) for a in sys.argv[1:]]:
    rec, zs, task, w = move(i)
    zi_old = sum(wt * atlas.z[n, 0] for n, wt in w.items())
    best = {}
    for node, _wt in w.items():
        best[node] = np.asarray(jp.optimize(robot, move_task(atlas.spec, nodes[node]), M=8, search="best").z)
    zi_new = sum(wt * best[n] for n, wt in w.items())
    print("move", i)
    for label, z0 in [("interp old", zi_old), ("interp polished", zi_new)] + [
        (f"corner {n} w{wt:.2f}", best[n]) for n, wt in sorted(w.items(), key=lambda a: -a[1])[:4]
    ]:
        out = []
        for k, s in specs.items():
            r = optimize_from(robot, task, 8, s, DEFAULT, 1000, z0)
            out.append(f"{k} {100 * (r.total / rec.total - 1):+.2f}%")
        print(f" {label}: |z0-z*|/|z*| {np.linalg.norm(z0 - zs) / np.linalg.norm(zs):.3f} ", ", ".join(out), flush=True)
