"""From each corner's optimize answer, a long refinement at the move (README section 3)."""

import sys

import numpy as np
from probe_common import atlas, move, ms, nodes, refinement, robot

import jaxpallet as jp
from jaxpallet.cell.atlas import move_task, optimize_from
from jaxpallet.model.limits import DEFAULT

warm = refinement("atlas")
for i in [int(a) for a in sys.argv[1:]]:
    rec, zs, task, w = move(i)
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
