"""A damped Newton method instead of L-BFGS at the worst moves (README section 4)."""

import sys
import time

import jax
import jax.numpy as jnp
import numpy as np
from probe_common import ms, robot, store

import jaxpallet as jp
from jaxpallet.model.task import joint_boundary
from jaxpallet.search.objective import limit_terms, total_energy, violation
from jaxpallet.search.problem import Smoothing

jax.config.update("jax_enable_x64", True)
p = jp.Planner(robot, M=8, atlas="default", learn=False)


def merit_fn(problem, w, scale, rho):
    sm = Smoothing(sign_width=w, abs_width=w)

    def merit(z):
        e, g, grms, gc = limit_terms(problem, z, sm)
        pen = sum(jnp.sum(jnp.maximum(x, 0.0) ** 2) for x in (g, grms, gc))
        return e / scale + 0.5 * rho * pen

    return merit


@jax.jit
def newton_step(problem, z, w, scale, rho, mu):
    m = merit_fn(problem, w, scale, rho)
    f, g = jax.value_and_grad(m)(z)
    H = jax.hessian(m)(z)
    return f, g, H


@jax.jit
def meritval(problem, z, w, scale, rho):
    return merit_fn(problem, w, scale, rho)(z)


def newton(problem, z, widths, iters, rho=1e3):
    scale = float(total_energy(problem, z))
    n = 0
    for w in widths:
        mu = 1e-3
        for _it in range(iters):
            f, g, H = newton_step(problem, z, w, scale, rho, mu)
            H = np.asarray(H)
            g = np.asarray(g)
            n += 1
            lam, V = np.linalg.eigh(H)
            for _ in range(10):
                d = -V @ ((V.T @ g) / (np.abs(lam) + mu * max(1.0, np.max(np.abs(lam)))))
                fn = float(meritval(problem, z + d, w, scale, rho))
                n += 1
                if fn < f:
                    z = z + d
                    mu = max(mu / 3, 1e-8)
                    break
                mu *= 10
    return z, n


for i in [int(a) for a in sys.argv[1:]]:
    rec, zs = store.load(f"in{i:03d}")
    task = jp.task_from_config({"name": "x", "start": ms[i][0], "end": ms[i][1], "duration": 3.0, "payload": ms[i][2]})
    b = joint_boundary(robot, task)
    coarse, report = p._problems(task, b, None)
    starts, sources, pred, _ = p.candidates(task, coarse)
    ref = rec.total
    for k in range(2):
        z0 = jnp.asarray(starts[k])
        for widths, iters in (([0.05, 0.01], 8), ([0.05, 0.01], 15), ([1.0, 0.2, 0.05, 0.01], 8)):
            t0 = time.time()
            z, n = newton(coarse, z0, widths, iters)
            dt = time.time() - t0
            e = float(total_energy(report, z))
            v = float(violation(report, z))
            print(
                f"move {i} start {sources[k]}: start {100 * (float(total_energy(report, z0)) / ref - 1):+.2f}% newton {widths} x{iters}: {100 * (e / ref - 1):+.3f}% viol {v:.2e} evals {n} {dt:.2f}s",  # noqa: E501
                flush=True,
            )
