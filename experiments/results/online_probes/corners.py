import json
import sys
import time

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
d = json.load(open("experiments/results/online.json"))["inside, first pass"]["rows"]
ms = moves(200, VOLUME, 0)
worst = sorted(range(200), key=lambda i: -d[i]["gap_pct"])[: int(sys.argv[1])]
warm = SearchSpec(name="probe", strategy="none", refine=load_refine("atlas"))
nodes = atlas.spec.nodes()
for i in worst:
    rec, z = store.load(f"in{i:03d}")
    task = jp.task_from_config({"name": "x", "start": ms[i][0], "end": ms[i][1], "duration": 3.0, "payload": ms[i][2]})
    w = atlas._weights(np.concatenate([ms[i][0][:3], ms[i][1][:3], [ms[i][2]]]))
    out = []
    t0 = time.time()
    for node, wt in w.items():
        if wt < 1e-9:
            continue
        r = optimize_from(robot, move_task(atlas.spec, nodes[node]), 8, warm, DEFAULT, 1000, np.asarray(z))
        e0 = atlas.energy[node, 0]
        out.append((node, wt, r.total / e0 - 1, r.feasible))
    imp = [o for o in out if o[2] < -1e-3 and o[3]]
    print(
        f"move {i} gap {d[i]['gap_pct']:.3f}% ref {rec.total:.1f}: corners {len(out)}, improved >0.1%: {len(imp)}, "
        f"best {100 * min(o[2] for o in out):+.2f}%, weighted {100 * sum(o[1] * min(o[2], 0) for o in out):+.3f}%  ({time.time() - t0:.0f}s)",  # noqa: E501
        flush=True,
    )
