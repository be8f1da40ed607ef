"""Fourier synthesis of q, q̇, q̈, jerk: matrix product against FFT, per order M.

    .venv/bin/python experiments/bench/synthesis.py [--repeats 7]

Times the synthesis alone for a population of 50 (3 joints each) on the default sample
count for each M, then the whole population energy with each method. The crossover sets
``jaxpallet.fourier.FFT_ABOVE_M`` (``synthesis: auto``).
"""

from __future__ import annotations

import argparse

import jax
import jax.numpy as jnp
import numpy as np
from common import block, machine, median_time

import jaxpallet as jp
from jaxpallet.motion import synthesis as F
from jaxpallet.search import objective as ev_objective
from jaxpallet.search import problem as ev_problem


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--orders", type=int, nargs="*", default=[8, 64, 256, 400, 500, 600])
    args = ap.parse_args()
    robot, task = jp.load_robot(), jp.load_task("paper")
    print(f"machine: {machine()}")
    print("| M | samples N | synth matmul ms | synth FFT ms | energy matmul ms | energy FFT ms | faster |")
    print("|---:|---:|---:|---:|---:|---:|---|")
    for M in args.orders:
        row = {}
        for method in ("matmul", "fft"):
            problem = ev_problem.make_problem(robot, task, M, synthesis=method)
            pop = jnp.asarray(np.random.default_rng(0).normal(scale=0.02, size=(50, problem.dim)))

            @jax.jit
            def synth(problem, pop):
                def one(z):
                    c = ev_problem.coefficients(problem, z)
                    return F.synthesize(problem.family, problem.basis, c, problem.grid.size, problem.synthesis)

                return jax.vmap(one)(pop)

            row[f"synth_{method}"], _ = median_time(lambda: block(synth(problem, pop)), args.repeats)
            row[f"energy_{method}"], _ = median_time(lambda: block(ev_objective.population_fitness(problem, pop)), args.repeats)
            row["N"] = problem.grid.size
        faster = "matmul" if row["energy_matmul"] <= row["energy_fft"] else "fft"
        print(
            f"| {M} | {row['N']} | {row['synth_matmul'] * 1e3:.2f} | {row['synth_fft'] * 1e3:.2f} | "
            f"{row['energy_matmul'] * 1e3:.1f} | {row['energy_fft'] * 1e3:.1f} | {faster} |"
        )


if __name__ == "__main__":
    main()
