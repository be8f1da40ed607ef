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
warm = SearchSpec(name="probe", strategy="none", refine=load_refine("atlas"))
nodes = atlas.spec.nodes()
for i in [int(a) for a in sys.argv[1:]]:
    rec, zs = store.load(f"in{i:03d}")
    zs = np.asarray(zs)
    task = jp.task_from_config({"name": "x", "start": ms[i][0], "end": ms[i][1], "duration": 3.0, "payload": ms[i][2]})
    w = atlas._weights(np.concatenate([ms[i][0][:3], ms[i][1][:3], [ms[i][2]]]))
    print("move", i, "ref", rec.total, "end", ms[i][1][:3], ms[i][2])
    for node, wt in sorted(w.items(), key=lambda a: -a[1])[:6]:
        b = jp.optimize(robot, move_task(atlas.spec, nodes[node]), M=8, search="best")
        zb = np.asarray(b.z)
        r = optimize_from(robot, task, 8, warm, DEFAULT, 1000, zb)
        # and back: ref's z at the node
        print(
            f" node {node} w {wt:.2f} {nodes[node][3:]} best@node {b.total:.1f} |z*-zb|/|z*| {np.linalg.norm(zs - zb) / np.linalg.norm(zs):.3f} refine@move from it {100 * (r.total / rec.total - 1):+.2f}%",  # noqa: E501
            flush=True,
        )
