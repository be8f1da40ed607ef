"""Value and gradient of one trajectory's objective, what the gradient searches (L-BFGS)
evaluate at every step: median ms per order M, without limits (the energy) and under the
default limits (the augmented Lagrangian's energy and constraints), compiled as the
searches compile them.

    .venv/bin/python experiments/bench/gradient.py [--orders 8 32 64 128 256 600] [--repeats 15]
    PYTHONPATH=<checkout> .venv/bin/python experiments/bench/gradient.py    # an earlier commit

The smoothing widths are those of a middle continuation stage (1 rad/s, 1 W).
"""

from __future__ import annotations

import argparse
import time

import jax
import jax.numpy as jnp
import numpy as np
from common import block, machine, median_time

import jaxpallet as jp
from jaxpallet.model import limits as L
from jaxpallet.search import objective as ev_objective
from jaxpallet.search import problem as ev_problem
from jaxpallet.search.programs import compiler_options


def lagrangian(problem, smoothing):
    def f(x):
        value = ev_objective.objective(problem, x, smoothing)
        if not problem.constrained:
            return value
        g, g_rms = ev_objective.constraint_values(problem, x, smoothing)
        return value + jnp.sum(jnp.maximum(g, 0.0) ** 2) + jnp.sum(jnp.maximum(g_rms, 0.0) ** 2)

    return jax.jit(jax.value_and_grad(f))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--orders", type=int, nargs="*", default=[8, 32, 64, 128, 256, 600])
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args()
    robot, task = jp.load_robot(), jp.load_task("paper")
    smoothing = ev_problem.Smoothing(sign_width=jnp.asarray(1.0), abs_width=jnp.asarray(1.0))
    print(f"machine: {machine()}; package {jp.__file__}")
    print("| M | samples N | limits off, ms | default limits, ms |")
    print("|---:|---:|---:|---:|")
    for M in args.orders:
        times = []
        for spec in (L.NONE, L.DEFAULT):
            problem = ev_problem.make_problem(robot, task, M, limits=spec)
            z = jnp.asarray(np.random.default_rng(0).normal(scale=0.02, size=(problem.dim,)))
            executable = jax.jit(lagrangian(problem, smoothing)).lower(z).compile(compiler_options=compiler_options() or None)
            times.append(median_time(lambda executable=executable, z=z: block(executable(z)), args.repeats)[0])
        print(f"| {M} | {problem.grid.size} | {times[0] * 1e3:.2f} | {times[1] * 1e3:.2f} |", flush=True)


if __name__ == "__main__":
    t0 = time.perf_counter()
    main()
    print(f"({time.perf_counter() - t0:.0f} s)")
