"""Newton polish of a sweep answer (limits off): does the gap to the table close?"""

import base64
import gzip
import json
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

import jaxpallet as jp
from jaxpallet.search.objective import objective, total_energy

M = int(sys.argv[1])
src = sys.argv[2]
widths = [float(w) for w in sys.argv[3].split(",")]
robot, task = jp.load_robot(), jp.load_task("paper")
problem = jp.make_problem(robot, task, M, samples=8 * max(M, 16) if M > 16 else 1000, limits=jp.limits_spec("none"))
report = jp.make_problem(robot, task, M, samples=4800, limits=jp.limits_spec("none"))
rec = [json.loads(line) for line in gzip.open(src, "rt") if json.loads(line)["M"] == M][-1]


z = jnp.asarray(np.frombuffer(base64.b64decode(rec["z"]), dtype="<f8").copy())
print("start", rec["reached"], float(total_energy(report, z)), "dim", z.size, flush=True)
for w in widths:
    sm = jp.Smoothing(jnp.asarray(w), jnp.asarray(w))
    f = jax.jit(lambda x: objective(problem, x, sm))
    g = jax.jit(jax.grad(lambda x: objective(problem, x, sm)))
    H = jax.jit(jax.hessian(lambda x: objective(problem, x, sm)))
    t0 = time.time()
    lam = 1e-6
    for _it in range(40):
        fx, gx, Hx = f(z), g(z), H(z)
        Hn = np.asarray(Hx)
        ev = np.linalg.eigvalsh(Hn)
        while True:
            step = -np.linalg.solve(Hn + lam * max(abs(ev).max(), 1) * np.eye(z.size), np.asarray(gx))
            zn = z + step
            if float(f(zn)) < float(fx):
                lam = max(lam / 3, 1e-12)
                break
            lam *= 10
            if lam > 1e3:
                break
        if lam > 1e3:
            break
        dec = float(fx) - float(f(zn))
        z = zn
        if dec < 1e-9 * float(fx):
            break
    print(
        f"w={w} it={_it} f={float(f(z)):.4f} exact={float(total_energy(report, z)):.4f}",
        f"mineig={ev.min():.3g} maxeig={ev.max():.3g} {time.time() - t0:.1f}s",
        flush=True,
    )
