"""Wall time and energy of search runs: each preset and order over several seeds.

    .venv/bin/python experiments/bench/search.py [--seeds 3] [--runs ga_paper:8 cma:600 ...]

Compilation is timed apart (once per preset and shape); the run time is the compiled
while_loop alone. Medians over the seeds.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np
from common import machine

import jaxpallet as jp
from jaxpallet.io.configs import load_preset
from jaxpallet.search import problem as ev_problem
from jaxpallet.search import starts as ev_starts
from jaxpallet.search.evolution import SearchSpec, run_search
from jaxpallet.spec import from_config


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--runs", nargs="*", default=["ga_paper:8", "ga_paper:600", "cma:8", "cma:600"])
    args = ap.parse_args()
    robot, task = jp.load_robot(), jp.load_task("paper")
    print(f"machine: {machine()}")
    print("| search | M | dims | evaluations (median) | compile s | run s (median) | energy J min / median / max |")
    print("|---|---:|---:|---:|---:|---:|---|")
    for item in args.runs:
        preset, M = item.split(":")
        spec = dataclasses.replace(from_config(SearchSpec, load_preset("search", preset), "search"), progress_every=0)
        problem = ev_problem.make_problem(robot, task, int(M))
        z0 = ev_starts.polynomial_start(robot, task, problem)
        energies, runs, evals, compile_s = [], [], [], 0.0
        for seed in range(args.seeds):
            result, timing = run_search(spec, problem, z0, seed)
            compile_s += timing["compile_s"]
            energies.append(float(result.best_fitness))
            runs.append(timing["run_s"])
            evals.append(int(result.evaluations))
        e = np.array(energies)
        print(
            f"| {preset} ({spec.resolved_strategy(problem.dim)}) | {M} | {problem.dim} | {int(np.median(evals))} | "
            f"{compile_s:.1f} | {np.median(runs):.1f} | {e.min():.1f} / {np.median(e):.1f} / {e.max():.1f} |"
        )


if __name__ == "__main__":
    main()
