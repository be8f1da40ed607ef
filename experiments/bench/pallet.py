"""A whole pallet planned warm, against every transfer planned alone with the best preset.

    .venv/bin/python experiments/bench/pallet.py [--atlas default] [--references-only]

Runs ``experiment=pallet`` (the default pattern: 80 transfers, the robot's default limits,
M = 8; each transfer from the nearest transfer planned before or from the atlas, the best
preset as the fallback) into a fresh folder, with the compilation cache as it is (run it
twice for the warm-cache figure), and reports its planning time, how each transfer
started, and each transfer's energy against ``jaxpallet.optimize(..., search="best")`` on
the same move (those references are kept in ``--reference`` and read back on a rerun;
``--references-only`` computes them and stops).
"""

from __future__ import annotations

import argparse
import collections
import json
import shutil
import tempfile
from pathlib import Path

import numpy as np
from common import machine

import jaxpallet as jp
from jaxpallet.cli import compose_config, run
from jaxpallet.io.stores import RunStore
from jaxpallet.spec import from_config


def _start_kind(started_from: str) -> str:
    """How a move started, without the move's name: the atlas, a move planned before, or the full search."""
    if "full search" in started_from:
        return "the full search"
    return "the atlas" if started_from.startswith("atlas") else "a move planned before"


def references(robot, moves, store: RunStore) -> dict[str, float]:
    out = {}
    for i, m in enumerate(moves):
        found = store.load(m.key, with_z=False)
        if found is None:
            r = jp.optimize(robot, m.task, M=8, search="best", name=m.key)
            store.save(m.key, "best", r.record, r.z)
            found = (r.record, None)
            print(f"  reference {i + 1}/{len(moves)} {m.key}: {r.total:.3f} J", flush=True)
        out[m.key] = found[0].total
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--atlas", default=None, help="planning.atlas (default: the experiment's)")
    ap.add_argument("--reference", default="experiments/results/pallet_reference")
    ap.add_argument("--references-only", action="store_true")
    ap.add_argument("--shard", default="0/1", help="K/N: with --references-only, every N-th move from the K-th (parallel processes)")
    ap.add_argument("--out", default="experiments/results/pallet_bench.json")
    args = ap.parse_args()
    robot = jp.load_robot()
    moves, _ = jp.transfers(robot, from_config(jp.PalletSpec, {}, "pallet"))
    store = RunStore(Path(args.reference))
    if args.references_only:
        k, n = (int(x) for x in args.shard.split("/"))
        references(robot, moves[k::n], store)
        return
    folder = Path(tempfile.mkdtemp(prefix="pallet_bench_"))
    overrides = ["experiment=pallet", f"output_dir={folder}", "figures=false"] + ([f"planning.atlas={args.atlas}"] if args.atlas else [])
    result = run(compose_config(overrides))
    shutil.rmtree(folder, ignore_errors=True)
    ref = references(robot, moves, store)
    gaps = {m.transfer.key: 100.0 * (m.optimum.total / ref[m.transfer.key] - 1.0) for m in result.moves}
    starts = collections.Counter(_start_kind(m.optimum.search_info.started_from) for m in result.moves)
    fallbacks = sum("full search" in m.optimum.search_info.started_from for m in result.moves)
    summary = {
        "machine": machine(),
        "planning_s": result.planning_s,
        "transfers": len(result.moves),
        "within_limits": sum(m.optimum.feasible for m in result.moves),
        "full_searches": fallbacks,
        "gap_median_pct": float(np.median(list(gaps.values()))),
        "gap_worst_pct": max(gaps.values()),
        "worst": max(gaps, key=gaps.get),
        "above_0.1pct": sum(g > 0.1 for g in gaps.values()),
        "started": dict(starts),
        "gaps": gaps,
    }
    Path(args.out).write_text(json.dumps(summary, indent=1))
    print(f"\n{machine()}")
    print("| transfers | planning s | within limits | full searches | gap to alone: median | worst | above 0.1% |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    s = summary
    print(f"| {s['transfers']} | {s['planning_s']:.1f} | {s['within_limits']} | {s['full_searches']} | {s['gap_median_pct']:+.3f}% | "
          f"{s['gap_worst_pct']:+.3f}% ({s['worst']}) | {s['above_0.1pct']} |")  # fmt: skip
    print("started from: " + ", ".join(f"{k}: {v}" for k, v in starts.items()))


if __name__ == "__main__":
    main()
