"""Population-energy throughput of the jit + vmap evaluator, in trajectory-samples per second.

    .venv/bin/python experiments/bench/evaluator.py [--repeats 7] [--populations 50] [--orders 8 600]

A trajectory-sample is one time sample of one individual's motion through the whole
model (synthesis, inverse dynamics, friction, spring, motor, energy integral).
"""

from __future__ import annotations

import argparse
import time

import jax.numpy as jnp
import numpy as np
from common import block, machine, median_time

import jaxpallet as jp
from jaxpallet.search import problem as ev


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--populations", type=int, nargs="*", default=[50])
    ap.add_argument("--orders", type=int, nargs="*", default=[8, 600])
    args = ap.parse_args()
    robot, task = jp.load_robot(), jp.load_task("paper")
    print(f"machine: {machine()}")
    print("| population | M | samples N | compile s | median ms | min ms | trajectory-samples/s |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for P in args.populations:
        for M in args.orders:
            problem = ev.make_problem(robot, task, M)
            pop = jnp.asarray(np.random.default_rng(0).normal(scale=0.02, size=(P, problem.dim)))
            t0 = time.perf_counter()
            block(ev.population_fitness(problem, pop))
            compile_s = time.perf_counter() - t0
            med, best = median_time(lambda: block(ev.population_fitness(problem, pop)), args.repeats)
            n = problem.grid.size
            print(f"| {P} | {M} | {n} | {compile_s:.2f} | {med * 1e3:.1f} | {best * 1e3:.1f} | {P * n / med:.3g} |")


if __name__ == "__main__":
    main()
