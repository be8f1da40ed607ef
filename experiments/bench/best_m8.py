"""The best M = 8 energy known here: CMA-ES restarts, then the exact energy on fine grids.

    .venv/bin/python experiments/bench/best_m8.py [--seeds 6] [--population 100] [--sigma 0.15]

Each seed runs CMA-ES (evosax, 100 000 evaluations on a 500-sample grid) from the 3-4-5
path; the result is evaluated exactly on 1000 and 4800 samples. The lowest is the
reference the sweep's M = 8 result is held to (within 0.5%).
"""

from __future__ import annotations

import argparse

import jax
import jax.numpy as jnp
import numpy as np
from common import machine

import jaxpallet as jp
from jaxpallet.search import objective as ev_objective
from jaxpallet.search import problem as ev_problem
from jaxpallet.search import starts as ev_starts
from jaxpallet.search.evolution import SearchSpec, run_search


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=6)
    ap.add_argument("--population", type=int, default=100)
    ap.add_argument("--sigma", type=float, default=0.15)
    args = ap.parse_args()
    robot, task = jp.load_robot(), jp.load_task("paper")
    search_grid = ev_problem.make_problem(robot, task, 8, samples=500)
    fine = {n: ev_problem.make_problem(robot, task, 8, samples=n) for n in (1000, 4800)}
    energy = jax.jit(ev_objective.total_energy)
    z0 = ev_starts.polynomial_start(robot, task, search_grid)
    spec = SearchSpec(
        name="cma", strategy="CMA_ES", population_size=args.population, max_generations=100_000 // args.population,
        stall_generations=100_000, function_tolerance=1e-7, init_std=args.sigma, progress_every=0,
    )  # fmt: skip
    print(f"machine: {machine()}")
    print("| seed | E (1000 samples) J | E (4800 samples) J |\n|---:|---:|---:|")
    best = []
    for seed in range(args.seeds):
        result, _ = run_search(spec, search_grid, z0, seed)
        z = jnp.asarray(result.best)
        e = {n: float(energy(p, z)) for n, p in fine.items()}
        best.append(e[1000])
        print(f"| {seed} | {e[1000]:.3f} | {e[4800]:.3f} |", flush=True)
    print(f"\nbest: {min(best):.3f} J (seed {int(np.argmin(best))}); median {np.median(best):.3f} J")


if __name__ == "__main__":
    main()
