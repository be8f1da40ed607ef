"""Each corner's answer moved to the move by its sensitivity, interpolated (README section 4)."""

import sys

import jax
import jax.numpy as jnp
import numpy as np
from probe_common import move, refinement, robot

import jaxpallet as jp
from jaxpallet.cell.atlas import move_task, optimize_from
from jaxpallet.model.limits import DEFAULT
from jaxpallet.model.task import joint_boundary
from jaxpallet.search.objective import penalised_objective, total_energy
from jaxpallet.search.problem import Smoothing

p = jp.Planner(robot, M=8, atlas="default", learn=False)
atlas = p.atlas
nodes = atlas.spec.nodes()
online = refinement("online")
W = float(sys.argv[1]) if len(sys.argv) > 1 else 0.01


def f(problem, z, th):
    pr = problem.replace(qf=problem.qf.at[:3].set(th[:3]), payload=th[3])
    e, pen = penalised_objective(pr, z, Smoothing(sign_width=jnp.asarray(W), abs_width=jnp.asarray(W)))
    return e + 1e3 * pen


@jax.jit
def sens(problem, z):
    th = jnp.concatenate([problem.qf[:3], problem.payload[None]])
    H = jax.hessian(f, argnums=1)(problem, z, th)
    B = jax.jacfwd(jax.grad(f, argnums=1), argnums=2)(problem, z, th)
    return -jnp.linalg.solve(H + 1e-9 * jnp.eye(H.shape[0]) * jnp.trace(H) / H.shape[0], B), th


for i in [int(a) for a in sys.argv[2:]]:
    rec, zs, task, w = move(i)
    zs = zs.ravel()
    coarse, report = p._problems(task, joint_boundary(robot, task), None)
    th_i = np.concatenate([np.asarray(coarse.qf[:3]), [float(coarse.payload)]])
    zi = sum(wt * atlas.z[n, 0] for n, wt in w.items())
    zt = 0.0
    for n, wt in w.items():
        tn = move_task(atlas.spec, nodes[n])
        cn, _ = p._problems(tn, joint_boundary(robot, tn), None)
        S, th_n = sens(cn, jnp.asarray(atlas.z[n, 0]))
        zt = zt + wt * (atlas.z[n, 0] + np.asarray(S) @ (th_i - np.asarray(th_n)))
    for label, z0 in (("interp", zi), ("tangent", zt)):
        r = optimize_from(robot, task, 8, online, DEFAULT, 1000, z0)
        e0 = float(total_energy(report, jnp.asarray(z0)))
        print(
            f"move {i} {label}: |z0-z*|/|z*| {np.linalg.norm(z0 - zs) / np.linalg.norm(zs):.3f} start {100 * (e0 / rec.total - 1):+.2f}% online-refined {100 * (r.total / rec.total - 1):+.2f}%",  # noqa: E501
            flush=True,
        )
