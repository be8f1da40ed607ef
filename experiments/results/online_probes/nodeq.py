"""The packaged atlas's nodes against optimize at the node itself (README section 1)."""

import sys
import time

import numpy as np
from probe_common import atlas, nodes, robot

import jaxpallet as jp
from jaxpallet.cell.atlas import move_task

_, lattice = atlas.spec.lattice()
lattice = set(int(i) for i in lattice)
rng = np.random.default_rng(5)
pick = rng.choice(len(nodes), int(sys.argv[1]), replace=False)
for n in pick:
    t0 = time.time()
    b = jp.optimize(robot, move_task(atlas.spec, nodes[n]), M=8, search="best")
    print(
        f"node {n} {'L' if n in lattice else 'f'} {np.round(nodes[n][3:], 3)} stored {atlas.energy[n, 0]:.2f} best {b.total:.2f} {100 * (b.total / atlas.energy[n, 0] - 1):+.3f}% feas {b.feasible} {time.time() - t0:.1f}s",  # noqa: E501
        flush=True,
    )
