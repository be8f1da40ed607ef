"""What the sweep's curve costs where it bends (issue 28): a cold continuation's length
against its energy, and a warm chain of orders against the best known.

Limits off, the paper's task, L-BFGS (memory 200) on the smoothed model, the search's grid
max(300, 4 x bucket) samples, energies on the sweep's 4800-sample report grid, gaps
against ``jaxpallet/best_known.csv`` (the lower of its 1000- and 4800-sample entries).

1. From the 3-4-5 path, 16 geometric stages of widths 100 -> 0.01 (the best preset's
   ``cold16``), ``--steps`` steps a stage, at ``--orders``.
2. A warm chain: a cold continuation (1500 steps a stage) at M = 8, then each order up to
   ``--top`` refined from the previous one's answer embedded exactly, by a near-exact
   refinement (widths 0.05, 0.01) and by a short continuation (2 -> 0.01), 500 steps a
   stage; the better of the refined and the embedded answer is kept.

Run times are with the programs compiled (each case runs once first).

    python experiments/bench/continuation.py [--steps 200,500,1500] [--orders 20,32,50] [--top 52]
"""

from __future__ import annotations

import argparse
import time

import jax.numpy as jnp
import numpy as np
from common import machine

import jaxpallet as jp
from jaxpallet.plan import best_known
from jaxpallet.search.objective import total_energy
from jaxpallet.search.problem import carried, make_problem
from jaxpallet.search.starts import fit_problem, polynomial_starts

NONE = jp.limits_spec("none")
BUCKETS = (8, 16, 32, 64, 128)


def widths_search(widths, steps: int) -> jp.SearchSpec:
    w = [float(x) for x in widths]
    return jp.search_spec(
        {
            "name": "bench",
            "strategy": "none",
            "refine": {"sign_widths": w, "abs_widths": w, "iterations": steps, "memory": 200, "tolerance": 1e-10},
        }
    )


def problems(robot, task, M: int):
    bucket = next(b for b in BUCKETS if b >= M)
    search = make_problem(robot, task, M, bucket=bucket, samples=max(300, 4 * bucket), limits=NONE)
    return search, make_problem(robot, task, M, bucket=bucket, samples=4800, limits=NONE)


def best(robot, task, M: int) -> float | None:
    table = best_known.read_table()
    found = [table[k].energy_J for N in (1000, 4800) if (k := best_known.problem_key(robot, task, M, N, NONE)) in table]
    return min(found) if found else None


def gap(e: float, ref: float | None) -> str:
    return "" if ref is None else f"{100 * (e / ref - 1):+.3f}%"


def timed(spec, problem, z0) -> tuple[np.ndarray, float]:
    jp.run_method(spec, problem, jnp.asarray(z0), 0)  # compiled (and run) once first
    t = time.perf_counter()
    found = jp.run_method(spec, problem, jnp.asarray(z0), 0)
    return np.asarray(found.z), time.perf_counter() - t


def cold_table(robot, task, orders, steps) -> None:
    print("\n1. cold continuation from 3-4-5, 16 stages 100 -> 0.01 (energy J on 4800 samples, gap, run s)")
    print("| M | " + " | ".join(f"{s} steps/stage" for s in steps) + " | best known |")
    print("|---:|" + "---:|" * (len(steps) + 1))
    for M in orders:
        search, report = problems(robot, task, M)
        z0 = np.asarray(polynomial_starts(search, fit_problem(robot, task, search), ("poly345",)))[0]
        ref, cells = best(robot, task, M), []
        for s in steps:
            z, dt = timed(widths_search(np.geomspace(100, 0.01, 16), s), search, z0)
            e = float(total_energy(report, jnp.asarray(z)))
            cells.append(f"{e:.2f} ({gap(e, ref)}, {dt:.1f} s)")
        print(f"| {M} | " + " | ".join(cells) + f" | {ref:.3f} |")


def chain(robot, task, top: int, widths, label: str) -> None:
    search, report = problems(robot, task, 8)
    z0 = np.asarray(polynomial_starts(search, fit_problem(robot, task, search), ("poly345",)))[0]
    z, _ = timed(widths_search(np.geomspace(100, 0.01, 16), 1500), search, z0)
    previous, spec, total_s, rows = search, widths_search(widths, 500), 0.0, []
    for M in range(9, top + 1):
        search, report = problems(robot, task, M)
        start = carried(previous, jnp.asarray(z), search)
        t = time.perf_counter()
        found = jp.run_method(spec, search, start, 0)
        total_s += time.perf_counter() - t
        e_start, e = float(total_energy(report, start)), float(total_energy(report, jnp.asarray(found.z)))
        z, previous = (np.asarray(found.z), search) if e < e_start else (np.asarray(start), search)
        ref = best(robot, task, M)
        if ref is not None:
            rows.append(f"M = {M}: {min(e, e_start):.3f} J ({gap(min(e, e_start), ref)})")
    print(f"\n2. warm chain M = 9..{top}, {label}: {total_s:.0f} s (compiling included)\n   " + "; ".join(rows))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", default="200,500,1500")
    parser.add_argument("--orders", default="20,32,50")
    parser.add_argument("--top", type=int, default=52)
    args = parser.parse_args()
    robot, task = jp.load_robot(), jp.load_task("paper")
    print(machine())
    cold_table(robot, task, [int(x) for x in args.orders.split(",")], [int(x) for x in args.steps.split(",")])
    chain(robot, task, args.top, (0.05, 0.01), "near-exact refinement (0.05, 0.01) x 500 steps")
    chain(robot, task, args.top, (2.0, 0.3, 0.05, 0.01), "short continuation (2, 0.3, 0.05, 0.01) x 500 steps")


if __name__ == "__main__":
    main()
