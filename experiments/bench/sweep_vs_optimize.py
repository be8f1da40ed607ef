"""A sweep's E(M) against ``jaxpallet.optimize`` alone at the same orders (issue 28, item 1).

    .venv/bin/python experiments/bench/sweep_vs_optimize.py outputs/sweep/.../sweep.jsonl --limits none --orders 14 37 45 90

For every order given: the sweep's answer (the file's last record of the order) and
``jaxpallet.optimize(robot, task, M=M)`` with its default search (the best preset) under the
same limits, both measured on the sweep's report grid (4800 samples) and, under limits,
both checked within them; the sweep's gap to the standalone run and to the best-known
table where it holds the order. The target: the sweep never more than 0.1% above the
standalone run. Prints a table; run times are optimize's alone.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import jax.numpy as jnp
import numpy as np
from common import machine

import jaxpallet as jp
from jaxpallet.io.stores import SweepStore
from jaxpallet.plan import best_known

REPORT = 4800


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep", type=Path, help="a sweep's sweep.jsonl")
    ap.add_argument("--limits", default="default", choices=("none", "default"))
    ap.add_argument("--orders", type=int, nargs="+", required=True)
    ap.add_argument("--task", default="paper")
    args = ap.parse_args()
    robot, task = jp.load_robot(), jp.load_task(args.task)
    limits = jp.limits_spec("none" if args.limits == "none" else None)
    records = SweepStore(args.sweep).load(repair=False)
    print(f"machine: {machine()}; task {task.name}; limits {args.limits}; sweep {args.sweep}")
    print("| M | sweep J (reached) | optimize J (s) | sweep vs optimize | best known J | sweep gap |")
    print("|---:|---:|---:|---:|---:|---:|")
    worst = None
    for M in args.orders:
        if M not in records:
            print(f"| {M} | not in the sweep | | | | |")
            continue
        r = records[M]
        t = time.perf_counter()
        alone = jp.optimize(robot, task, M=M, limits=limits)
        seconds = time.perf_counter() - t
        problem = jp.make_problem(robot, task, M, samples=REPORT, limits=limits)
        e_alone = float(jp.total_energy(problem, jnp.asarray(np.asarray(alone.z).reshape(-1))))
        ok = limits == jp.limits_spec("none") or alone.record.feasible
        vs = 100 * (r.total / e_alone - 1)
        worst = vs if worst is None else max(worst, vs)
        entry = best_known.read_table().get(best_known.problem_key(robot, task, M, REPORT, limits))
        known = f"{entry.energy_J:.3f} | {100 * (r.total / entry.energy_J - 1):+.3f}%" if entry else " | "
        mark = "" if ok else " OUTSIDE"
        print(f"| {M} | {r.total:.3f} ({r.reached}) | {e_alone:.3f}{mark} ({seconds:.0f} s) | {vs:+.3f}% | {known} |", flush=True)
    print(f"\nworst: the sweep {worst:+.3f}% against optimize alone (target <= +0.1%)")


if __name__ == "__main__":
    main()
