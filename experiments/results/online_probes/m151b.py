import dataclasses
import sys

import numpy as np

sys.path.insert(0, "experiments/bench")
from pathlib import Path

from online import VOLUME, moves

import jaxpallet as jp
from jaxpallet.cell.atlas import move_task, optimize_from
from jaxpallet.io.stores import RunStore
from jaxpallet.model.limits import DEFAULT
from jaxpallet.search.evolution import SearchSpec
from jaxpallet.search.refine import load_refine

robot = jp.load_robot()
atlas = jp.load_atlas("jaxpallet/atlas_default.npz")
store = RunStore(Path("experiments/results/online_reference"))
ms = moves(200, VOLUME, 0)
specs = {k: SearchSpec(name="probe", strategy="none", refine=load_refine(k)) for k in ("online", "atlas_fill")}
wide = dataclasses.replace(load_refine("online"), sign_widths=(1.0, 0.2, 0.05, 0.01), abs_widths=(1.0, 0.2, 0.05, 0.01))
specs["online4"] = SearchSpec(name="probe", strategy="none", refine=wide)
nodes = atlas.spec.nodes()
for i in [int(a) for a in sys.argv[1:]]:
    rec, zs = store.load(f"in{i:03d}")
    zs = np.asarray(zs)
    task = jp.task_from_config({"name": "x", "start": ms[i][0], "end": ms[i][1], "duration": 3.0, "payload": ms[i][2]})
    w = atlas._weights(np.concatenate([ms[i][0][:3], ms[i][1][:3], [ms[i][2]]]))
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
