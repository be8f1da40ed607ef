"""Batched against one-at-a-time planning of a pallet's transfers (issue: the default
pattern at M = 8 with ``gradient``, batched at least 5x faster, under 5 minutes, each move
within 0.5% of the same move optimised alone).

Both run in this one process, on the same transfers, after one warm-up of each path (so
neither pays compilation in the timing; compile times are printed apart):

- one at a time: ``jaxpallet.optimize(robot, task, M=8, search="gradient")`` per transfer;
- batched: :func:`jaxpallet.plan.batch.plan_batch` over all of them, one compiled program
  per search stage, ``--vmap`` of them side by side.

    python experiments/bench/pallet.py                    # the default pattern, 80 transfers
    python experiments/bench/pallet.py --moves 16 --vmap 1 4
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import jaxpallet as jp
from jaxpallet.io.configs import load_preset
from jaxpallet.model.limits import DEFAULT
from jaxpallet.model.pallet import PalletSpec, transfers
from jaxpallet.plan.batch import plan_batch
from jaxpallet.plan.runs import make_plan
from jaxpallet.spec import from_config


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--moves", type=int, default=None, help="plan only the first N transfers (default: all)")
    parser.add_argument("--vmap", type=int, nargs="+", default=[1], help="batched widths to time (default: 1)")
    parser.add_argument("--search", default="gradient")
    parser.add_argument("--json", type=Path, default=None, help="also write every figure here")
    args = parser.parse_args()
    robot = jp.load_robot()
    spec = from_config(PalletSpec, load_preset("pallet", "default"), "pallet")
    moves = transfers(robot, spec)[0][: args.moves]
    plan = make_plan("pallet", {"law": "fourier", "M": 8}, load_preset("search", args.search), 0, DEFAULT)
    tasks = [m.task for m in moves]

    t0 = time.perf_counter()
    jp.optimize(robot, tasks[0], M=8, search=args.search)  # warm-up: compiles the one-at-a-time path
    warm_single = time.perf_counter() - t0
    t0 = time.perf_counter()
    alone = [jp.optimize(robot, t, M=8, search=args.search) for t in tasks]
    single_s = time.perf_counter() - t0
    e_alone = np.array([r.total for r in alone])

    rows = {}
    for width in args.vmap:
        t0 = time.perf_counter()
        plan_batch(plan, robot, tasks[: max(2, width)], batch_size=width)  # warm-up: compiles the batched path
        warm = time.perf_counter() - t0
        t0 = time.perf_counter()
        out = plan_batch(plan, robot, tasks, batch_size=width)
        seconds = time.perf_counter() - t0
        e = np.array([o.record["energy"]["sum"]["total"] for o, _ in out])
        rel = np.abs(e - e_alone) / e_alone
        rows[width] = {
            "seconds": seconds,
            "warmup_s": warm,
            "speedup": single_s / seconds,
            "max_rel_diff": float(rel.max()),
            "median_rel_diff": float(np.median(rel)),
            "feasible": int(sum(o.record["feasible"] for o, _ in out)),
            "total_J": float(e.sum()),
        }

    n = len(tasks)
    print(f"pallet {spec.name}: {n} transfers, M = 8, search {args.search}, default limits; one process, one run each")
    print(f"one optimize call at a time: {single_s:8.1f} s  ({single_s / n:.2f} s per move; warm-up incl. compile {warm_single:.1f} s)")
    print(f"{'batched, vmap width':<22}{'seconds':>9}{'s/move':>8}{'speed-up':>10}{'max |dE|/E':>12}{'median':>10}{'feasible':>10}")
    for width, r in rows.items():
        print(
            f"{width:<22d}{r['seconds']:>9.1f}{r['seconds'] / n:>8.2f}{r['speedup']:>9.2f}x"
            f"{r['max_rel_diff']:>12.2e}{r['median_rel_diff']:>10.2e}{r['feasible']:>6d}/{n}"
        )
    print(f"energy of all transfers: alone {e_alone.sum():.2f} J; alone within the limits: {sum(r.feasible for r in alone)}/{n}")
    if args.json:
        args.json.write_text(json.dumps({"moves": n, "single_s": single_s, "alone_J": e_alone.tolist(), "batched": rows}, indent=1))


if __name__ == "__main__":
    main()
