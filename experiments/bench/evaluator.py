"""Population-energy throughput of the jit + vmap evaluator, against the machine and the
independent NumPy model, with XLA's own cost analysis, all measured in one run.

    .venv/bin/python experiments/bench/evaluator.py [--repeats 7] [--populations 50 1000] [--orders 8 600]

A trajectory-sample is one time sample of one individual's motion through the whole model
(synthesis, inverse dynamics, friction, spring, motor, energy integral). Per case:

- samples/s of ``population_fitness`` (default chunking), median of ``--repeats``;
- the same run's NumPy matmul rate (float64 2048², GFLOP/s): a yardstick of the machine,
  and samples/s per GFLOP/s of it;
- flops, transcendentals and bytes accessed per trajectory-sample, from
  ``cost_analysis()`` of the compiled population energy, unchunked (a chunked program
  hides its loop body from the analysis);
- the speed-up over the independent NumPy model (jaxpallet/reference) called one
  trajectory at a time.

Runs against an older checkout too (``PYTHONPATH=<checkout> python <this file>``): it
finds the evaluator under either layout.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from common import block, machine, median_time

import jaxpallet as jp
from jaxpallet.reference import numpy_model as RN

try:  # the layered package (issue 9 on)
    from jaxpallet.search import problem as ev
    from jaxpallet.search.layout import make_layout
except ImportError:  # the flat package before it
    from jaxpallet.evaluator import make_layout  # type: ignore[no-redef]

    from jaxpallet import evaluator as ev  # type: ignore[no-redef]


def matmul_gflops(repeats: int = 5, n: int = 2048) -> float:
    a = np.random.default_rng(0).normal(size=(n, n))
    b = np.random.default_rng(1).normal(size=(n, n))
    med, _ = median_time(lambda: a @ b, repeats)
    return 2.0 * n**3 / med / 1e9


def cost_per_sample(problem, pop) -> dict[str, float]:
    whole = dataclasses.replace(problem, layout=make_layout(1, chunk_size=None))
    cost = ev.population_fitness.lower(whole, pop).compile().cost_analysis()
    cost = cost[0] if isinstance(cost, list) else cost
    n = pop.shape[0] * problem.grid.size
    return {
        k: float(cost.get(key, float("nan"))) / n
        for k, key in (("flops", "flops"), ("transcendentals", "transcendentals"), ("bytes", "bytes accessed"))
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--populations", type=int, nargs="*", default=[50, 1000])
    ap.add_argument("--orders", type=int, nargs="*", default=[8, 600])
    ap.add_argument("--numpy-trajectories", type=int, default=5, help="NumPy model calls timed per case (scaled to the population)")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    robot, task = jp.load_robot(), jp.load_task("paper")
    print(f"machine: {machine()}")
    gflops = matmul_gflops()
    print(f"NumPy float64 matmul (2048^2), this run: {gflops:.1f} GFLOP/s")
    print(
        "| population | M | samples N | median ms | samples/s | samples/s per GFLOP/s"
        " | flops/sample | transc./sample | bytes/sample | vs NumPy model |"
    )
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    rows = []
    for M in args.orders:
        problem = ev.make_problem(robot, task, M)
        n = problem.grid.size
        fitness_np = RN.FourierFitness(robot, problem.family, problem.q0, problem.qf, n)
        for P in args.populations:
            pop = np.random.default_rng(0).normal(scale=0.02, size=(P, problem.dim))
            pop_j = jnp.asarray(pop)
            block(ev.population_fitness(problem, pop_j))
            med, _ = median_time(lambda: block(ev.population_fitness(problem, pop_j)), args.repeats)
            k = min(P, args.numpy_trajectories)
            t_np, _ = median_time(lambda: [fitness_np(z) for z in pop[:k]], 3, warmup=1)
            t_np *= P / k
            cost = cost_per_sample(problem, pop_j)
            rate = P * n / med
            row = {"population": P, "M": M, "samples": n, "median_s": med, "samples_per_s": rate, "per_gflops": rate / gflops,
                   **cost, "vs_numpy": t_np / med}  # fmt: skip
            rows.append(row)
            print(
                f"| {P} | {M} | {n} | {med * 1e3:.1f} | {rate:.3g} | {rate / gflops:.3g} | {cost['flops']:.0f} | "
                f"{cost['transcendentals']:.1f} | {cost['bytes']:.0f} | {t_np / med:.1f}x |",
                flush=True,
            )
    if args.json:
        args.json.write_text(json.dumps({"machine": machine(), "matmul_gflops": gflops, "jax": jax.__version__, "rows": rows}, indent=1))


if __name__ == "__main__":
    t0 = time.perf_counter()
    main()
    print(f"({time.perf_counter() - t0:.0f} s)")
