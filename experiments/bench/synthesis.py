"""Fourier synthesis of q, q̇, q̈, jerk: matrix product against FFT, per order M.

    .venv/bin/python experiments/bench/synthesis.py [--repeats 7]

Times the synthesis alone for a population of 50 (3 joints each) on the default sample
count for each M, then the whole population energy with each method. The crossover sets
``jaxpallet.motion.synthesis.FFT_ABOVE_M`` (``synthesis: auto``). Then one trajectory's
refinement (one L-BFGS stage of 30 steps from the 3-4-5 path under the default limits, the
program the sweep and ``optimize`` refine with), ms per evaluation with each method: its
crossover sets ``ONE_TRAJECTORY_FFT_ABOVE_M`` (:func:`jaxpallet.search.problem.for_one`).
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
from jaxpallet.search.programs import run_program
from jaxpallet.search.refine import engine_settings, refine_program, schedule


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--orders", type=int, nargs="*", default=[8, 64, 256, 400, 500, 600])
    ap.add_argument("--one-orders", type=int, nargs="*", default=[16, 32, 64, 65, 128, 256, 400, 600])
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
    print()
    print("one trajectory's refinement (value and gradient a step), ms per evaluation")
    print("| M | samples N | matmul | FFT | matmul / FFT |")
    print("|---:|---:|---:|---:|---:|")
    spec = jp.RefineSpec(sign_widths=(0.05,), abs_widths=(0.05,), iterations=30, memory=200, tolerance=0.0, al_rounds=3)
    for M in args.one_orders:
        row = {}
        for method in ("matmul", "fft"):
            problem = ev_problem.make_problem(robot, task, M, synthesis=method, limits=jp.limits_spec("default"))
            z0 = jnp.asarray(jp.polynomial_start(robot, task, problem))
            run = lambda problem=problem, z0=z0: run_program(refine_program, engine_settings(spec), problem, z0, schedule(spec))[0]
            n = int(run().evaluations)  # (compiles)
            row[method], _ = median_time(lambda: block(run().best), args.repeats)
            row[method] /= n
            row["N"] = problem.grid.size
        print(f"| {M} | {row['N']} | {row['matmul'] * 1e3:.2f} | {row['fft'] * 1e3:.2f} | {row['matmul'] / row['fft']:.2f} |")


if __name__ == "__main__":
    main()
