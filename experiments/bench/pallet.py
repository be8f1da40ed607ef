"""A whole pallet planned, against every transfer planned alone by ``jaxpallet.optimize``.

    .venv/bin/python experiments/bench/pallet.py [--experiment pallet_fast] [--atlas default] [--references-only]
    .venv/bin/python experiments/bench/pallet.py --pallet pallet.layers=3 pallet.yaw=30 pallet.case=[0.5,0.35,0.3] \
        --reference experiments/results/pallet_reference_own --out experiments/results/pallet_bench_own.json

Runs ``experiment=pallet`` (or ``--experiment pallet_fast``; the default pattern: 80
transfers with the cell, the robot's default limits, M = 8; ``--pallet`` overrides
another pattern) into a fresh folder, with
the compilation cache as it is (run it twice for the warm-cache figure), and reports the
whole command's wall clock (the first answer, where the experiment writes one) and, where
its improvement runs on in the background, the time from the start until that ends, their
planning times, how each transfer was served, and each
transfer's energy against ``jaxpallet.optimize`` (its default search, the ``best``
preset) on the same move with the same cell and limits, and the price-of-clearance
moves (planned without the cell) against the same move planned alone without it. The
references are kept in ``--reference`` (``cell/`` and ``free/``) and read back on a
rerun; ``--references-only`` computes them and stops (``--shard K/N``: every N-th move,
for parallel processes).
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import json
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
from common import machine

import jaxpallet as jp
from jaxpallet.cell.detour import clears
from jaxpallet.cli import compose_config, run
from jaxpallet.io.stores import RunStore, fingerprint
from jaxpallet.jobs import background
from jaxpallet.model.geometry import CellSpec
from jaxpallet.model.load import robot_from_config
from jaxpallet.spec import from_config


def _start_kind(started_from: str) -> str:
    """How a move started, without the move's name: the atlas, the same move without the cell,
    a move planned before, a fresh continuation or the full search."""
    if "full search" in started_from:
        return "the full search"
    if "fresh continuation" in started_from:
        return "a fresh continuation"
    if "without the cell" in started_from:
        return "the move without the cell"
    return "the atlas" if started_from.startswith("atlas") else "a move planned before"


def references(robot, moves, store: RunStore, tag: str) -> dict[str, float]:
    """Each move planned alone by ``optimize`` (its default search) with the move's own
    cell (None: without one), kept in ``store`` under its fingerprint."""
    out = {}
    for i, m in enumerate(moves):
        fp = fingerprint({"reference": "optimize, its default search"}, (m.task, m.cell))
        found = store.load(m.key, fp, with_z=False)
        if found is None:
            t = time.perf_counter()
            r = jp.optimize(robot, m.task, M=8, name=m.key, cell=m.cell)
            store.save(m.key, fp, r.record, r.z)
            found = (r.record, None)
            print(f"  reference{tag} {i + 1}/{len(moves)} {m.key}: {r.total:.3f} J ({time.perf_counter() - t:.1f} s)", flush=True)
        out[m.key] = found[0].total
    return out


def pattern(overrides: list[str], experiment: str = "pallet"):
    """The robot, the pattern's transfers with its cell and without (the experiment's config)."""
    cfg = compose_config([f"experiment={experiment}", *overrides])
    robot = robot_from_config(cfg.robot)
    spec = from_config(jp.PalletSpec, cfg.get("pallet"), "pallet")
    cell = from_config(CellSpec, cfg.get("cell"), "cell")
    moves = jp.transfers(robot, spec, cell)[0]
    return robot, moves, [dataclasses.replace(m, cell=None) for m in moves]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--experiment", default="pallet", help="pallet, or pallet_fast")
    ap.add_argument("--atlas", default=None, help="planning.atlas (default: the experiment's)")
    ap.add_argument("--reference", default="experiments/results/pallet_reference")
    ap.add_argument("--references-only", action="store_true")
    ap.add_argument("--shard", default="0/1", help="K/N: with --references-only, every N-th move from the K-th (parallel processes)")
    ap.add_argument("--out", default="experiments/results/pallet_bench.json")
    ap.add_argument("--pallet", nargs="*", default=[], help="config overrides of the pattern (pallet.layers=3 ...)")
    args = ap.parse_args()
    robot, moves, free_moves = pattern(args.pallet, args.experiment)
    stores = RunStore(Path(args.reference) / "cell"), RunStore(Path(args.reference) / "free")
    if args.references_only:
        k, n = (int(x) for x in args.shard.split("/"))
        references(robot, moves[k::n], stores[0], "")
        references(robot, free_moves[k::n], stores[1], "@free")
        return
    folder = Path(tempfile.mkdtemp(prefix="pallet_bench_"))
    overrides = [f"experiment={args.experiment}", f"output_dir={folder}", "figures=false", *args.pallet]
    overrides += [f"planning.atlas={args.atlas}"] if args.atlas else []
    t0 = time.perf_counter()
    result = run(compose_config(overrides))
    wall = time.perf_counter() - t0
    stages = {"first": (result, wall)}
    if background.status(folder) is not None:  # the improvement runs on: wait for it, then read the pallet back
        state = background.wait(folder)
        done = time.perf_counter() - t0
        if state.get("state") != "done":
            raise SystemExit(f"the background improvement did not finish: {state}")
        planned = json.loads((folder / "pallet.json").read_text())["planning_s"]  # (the improvement's own, before the reread)
        again = run(compose_config([*overrides, "planning.background=false"]))  # every move read back
        stages["improved"] = (dataclasses.replace(again, planning_s=planned), done)
    shutil.rmtree(folder, ignore_errors=True)
    ref, ref_free = references(robot, moves, stores[0], ""), references(robot, free_moves, stores[1], "@free")
    summary = {"machine": machine(), "experiment": args.experiment, "pattern": args.pallet}
    summary |= {stage: _summary(plan, seconds, ref, ref_free) for stage, (plan, seconds) in stages.items()}
    Path(args.out).write_text(json.dumps(summary, indent=1))
    for stage in stages:
        _table(stage, summary[stage])


def _summary(result, wall: float, ref: dict[str, float], ref_free: dict[str, float]) -> dict:
    """One stage's figures: its wall clock from the command's start, the planning time, the
    checks and every transfer's gap to the same move planned alone."""
    gaps = {m.transfer.key: 100.0 * (m.optimum.total / ref[m.transfer.key] - 1.0) for m in result.moves}
    free_gaps = {m.transfer.key: 100.0 * (m.free.total / ref_free[m.transfer.key] - 1.0) for m in result.moves if m.free is not None}
    starts = collections.Counter(_start_kind(m.optimum.search_info.started_from) for m in result.moves)
    searched = lambda records: sum("full search" in r.search_info.started_from for r in records)
    return {
        "wall_s": wall,
        "planning_s": result.planning_s,
        "transfers": len(result.moves),
        "within_limits": sum(m.optimum.feasible for m in result.moves),
        "collisions": sum(not clears(m.optimum) for m in result.moves),
        "full_searches": searched(m.optimum for m in result.moves),
        "full_searches_free": searched(m.free for m in result.moves if m.free is not None),
        "cell": _gaps(gaps),
        "free": _gaps(free_gaps),
        "started": dict(starts),
        "gaps": gaps,
        "free_gaps": free_gaps,
    }


def _table(stage: str, s: dict) -> None:
    when = "the whole command" if stage == "first" else "the background improvement done"
    print(f"\n{machine()}; {stage}: {when} {s['wall_s']:.1f} s from the start (planning {s['planning_s']:.1f} s)")
    print("| transfers | with | within limits | collisions | full searches | gap to alone: median | worst | above 0.1% | above 1% |")
    print("|---:|---|---:|---:|---:|---:|---:|---:|---:|")
    for what, g, n in (("the cell", s["cell"], s["full_searches"]), ("no cell (price of clearance)", s["free"], s["full_searches_free"])):
        print(f"| {s['transfers']} | {what} | {s['within_limits']} | {s['collisions']} | {n} | {g['median_pct']:+.3f}% | "
              f"{g['worst_pct']:+.3f}% ({g['worst']}) | {g['above_0.1pct']} | {g['above_1pct']} |")  # fmt: skip
    print("started from: " + ", ".join(f"{k}: {v}" for k, v in s["started"].items()))


def _gaps(gaps: dict[str, float]) -> dict:
    worst = max(gaps, key=gaps.get)
    values = list(gaps.values())
    return {
        "median_pct": float(np.median(values)),
        "worst_pct": gaps[worst],
        "worst": worst,
        "above_0.1pct": sum(g > 0.1 for g in values),
        "above_1pct": sum(g > 1.0 for g in values),
    }


if __name__ == "__main__":
    main()
