"""Optimiser quality: each search preset's answer against the best found with more effort.

    .venv/bin/python experiments/bench/quality.py [--orders 8 20 50] [--limits none]

For each order M, every preset (``gradient``, ``hybrid``, ``cma``, ``ga_paper``) runs from
the 3-4-5 path with the given limits (``none`` by default: the unconstrained problem), and
so do two searches with far more effort: L-BFGS through a ten-stage continuation
(widths 20 … 0.02, 3000 steps a stage, memory 200), and the same refinement after a
CMA-ES stage (population 100, 1000 generations). The table gives each answer's exact
energy and its gap to the best of all (the "reference"); every energy is the exact model's
on the same 1000-sample grid (max(1000, 8 M)).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import jax.numpy as jnp
from common import machine

import jaxpallet as jp
from jaxpallet.io.configs import load_preset
from jaxpallet.model.limits import limits_from_config
from jaxpallet.search import problem as P
from jaxpallet.search.evolution import SearchSpec
from jaxpallet.search.method import run_method
from jaxpallet.search.refine import RefineSpec
from jaxpallet.spec import from_config

PRESETS = ("gradient", "hybrid", "cma", "ga_paper")
FINE = RefineSpec(
    sign_widths=(20, 10, 5, 2, 1, 0.5, 0.25, 0.1, 0.05, 0.02),
    abs_widths=(20, 10, 5, 2, 1, 0.5, 0.25, 0.1, 0.05, 0.02),
    iterations=3000,
    memory=200,
    tolerance=1e-9,
)


def efforts() -> dict[str, SearchSpec]:
    presets = {
        name: dataclasses.replace(from_config(SearchSpec, load_preset("search", name), "search"), progress_every=0) for name in PRESETS
    }
    presets["more effort: L-BFGS, 10 stages x 3000 steps"] = SearchSpec(name="fine", strategy="none", refine=FINE)
    presets["more effort: CMA-ES 100 x 1000, then the same"] = dataclasses.replace(presets["hybrid"], refine=FINE)
    return presets


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--orders", type=int, nargs="*", default=[8, 20, 50])
    ap.add_argument("--limits", default="none", help="none or default")
    ap.add_argument("--task", default="paper")
    args = ap.parse_args()
    robot, task = jp.load_robot(), jp.load_task(args.task)
    limits = limits_from_config("none" if args.limits == "none" else {})
    print(f"machine: {machine()}; task {task.name}; limits {args.limits}")
    for M in args.orders:
        problem = P.make_problem(robot, task, M, limits=limits)
        z0 = P.polynomial_start(robot, task, problem)
        rows = []
        for name, spec in efforts().items():
            t0 = time.perf_counter()
            z, info = run_method(spec, problem, z0, seed=0)
            wall = time.perf_counter() - t0
            rows.append(
                (
                    name,
                    float(P.total_energy(problem, jnp.asarray(z))),
                    float(P.violation(problem, jnp.asarray(z))),
                    wall,
                    info["evaluations"],
                )
            )
        best = min(e for _, e, v, _, _ in rows if v <= problem.slack)
        print(f"\nM = {M} ({problem.dim} free values): reference (best found) {best:.3f} J")
        print("| search | total J | vs reference % | within limits | wall s | evaluations |")
        print("|---|---:|---:|---|---:|---:|")
        for name, e, v, wall, n in rows:
            print(
                f"| {name} | {e:.3f} | {100 * (e / best - 1):+.3f} | {'yes' if v <= problem.slack else 'no'} | {wall:.1f} | {n} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
