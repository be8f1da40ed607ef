"""The worst moves' corners replaced by optimize's answers, the moves planned again (README section 2)."""

import dataclasses
import sys

import numpy as np
from probe_common import atlas, ms, nodes, robot, rows, worst

import jaxpallet as jp
from jaxpallet.cell.atlas import distinct, move_task

d = rows
worst = worst(int(sys.argv[1]))
z, e, f = atlas.z.copy(), atlas.energy.copy(), atlas.feasible.copy()
done = {}
for i in worst:
    w = atlas._weights(np.concatenate([ms[i][0][:3], ms[i][1][:3], [ms[i][2]]]))
    for node in w:
        if node in done:
            continue
        b = jp.optimize(robot, move_task(atlas.spec, nodes[node]), M=8, search="best")
        old = [(z[node, k], e[node, k], f[node, k]) for k in range(3) if np.isfinite(e[node, k])]
        z[node], e[node], f[node] = distinct([(np.asarray(b.z), b.total, b.feasible), *old], 3)
        done[node] = 100 * (e[node, 0] / atlas.energy[node, 0] - 1)
new = dataclasses.replace(atlas, z=z, energy=e, feasible=f)
print("nodes polished", len(done), f"median change {np.median(list(done.values())):.3f}% min {min(done.values()):.3f}%")
for name, a in (("old", atlas), ("polished", new)):
    p = jp.Planner(robot, M=8, atlas=a, learn=False)
    p.plan(*ms[0][:2], payload=ms[0][2])
    gaps = []
    for i in worst:
        r = p.plan(ms[i][0], ms[i][1], payload=ms[i][2], duration=3.0)
        gaps.append(100 * (r.total / d[i]["reference_J"] - 1))
    print(name, " ".join(f"{g:+.2f}" for g in gaps), flush=True)
