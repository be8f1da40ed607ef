"""Does the table's M = 20 answer (IPOPT's basin), embedded into M = 25 and refined as an anchor's warm start, reach the table's M = 25?"""

import time

import jax.numpy as jnp
import numpy as np

import jaxpallet as jp
from jaxpallet.search.problem import carried

robot, task = jp.load_robot(), jp.load_task("paper")
lim = jp.limits_spec("none")
src = np.load("/work/main/jaxpallet/best_known/paper_none_M20_N4800_259869bf.npz")
print(list(src.keys()))
z20 = jnp.asarray(src[next(iter(src.keys()))]).reshape(-1)
p20 = jp.make_problem(robot, task, 20, samples=4800, limits=lim)
print("M=20 table", float(jp.total_energy(p20, z20)))
for M in (25, 32):
    p = jp.make_problem(robot, task, M, samples=8 * M if M > 16 else 1000, limits=lim)
    rep = jp.make_problem(robot, task, M, samples=4800, limits=lim)
    z = carried(p20, z20, p)
    spec = jp.RefineSpec(
        sign_widths=(5.0, 1.0, 0.2, 0.05, 0.01), abs_widths=(5.0, 1.0, 0.2, 0.05, 0.01), iterations=400, memory=200, tolerance=1e-10
    )
    t = time.time()
    r, _ = jp.run_refine(spec, p, z)
    print(
        M,
        "embedded",
        float(jp.total_energy(rep, z)),
        "refined",
        float(jp.total_energy(rep, jnp.asarray(r.best))),
        round(time.time() - t, 1),
        "s",
    )
    spec2 = jp.RefineSpec(sign_widths=(0.05, 0.01), abs_widths=(0.05, 0.01), iterations=400, memory=200, tolerance=1e-10)
    r2, _ = jp.run_refine(spec2, p, z)
    print(M, "narrow refine", float(jp.total_energy(rep, jnp.asarray(r2.best))))
