"""Corners of the worst moves refined from the move's reference answer (README section 1)."""

import sys
import time

import numpy as np
from probe_common import atlas, move, nodes, refinement, robot, rows, worst

from jaxpallet.cell.atlas import move_task, optimize_from
from jaxpallet.model.limits import DEFAULT

d = rows
worst = worst(int(sys.argv[1]))
warm = refinement("atlas")
for i in worst:
    rec, z, task, w = move(i)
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
