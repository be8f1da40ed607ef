"""The first call of a small program, cold: a pallet's vertical segments and a polynomial
law's measures, each in a fresh process with an empty compilation cache.

    python experiments/bench/first_calls.py [--old CHECKOUT] [--repeats 2] [--out X.json]

``segments``: ``model.cycle.line_drive`` of one vertical segment for each law (the 3-4-5
and 4-5-6-7 profiles): two programs. ``polynomial measures``: ``plan.assess.polynomial_measures``
of a transfer of the default pallet for both laws, with and without a detour and with and
without its cell (one program each with and without the cell). Per case: the wall clock
of the first calls (tracing, lowering, compiling and running), XLA's compile seconds and
the tracing seconds (from JAX's events, :mod:`jaxpallet._compiles`), the median of
``--repeats`` fresh processes. ``--old``: the same cases run from another checkout (a
``git worktree``), interleaved with this one's, on the same virtualenv.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

CASE = r"""
import json, sys, time
import jax.numpy as jnp
import jaxpallet as jp
from jaxpallet._compiles import compile_log
from jaxpallet.model.geometry import CellSpec
from jaxpallet.spec import from_config
robot = jp.load_robot("md1200yj")
case = sys.argv[1]
with compile_log() as log:
    t0 = time.perf_counter()
    if case == "segments":
        from jaxpallet.model.cycle import line_drive
        for law in ("poly345", "poly4567"):
            line_drive(robot, [1.9, 0.3, 0.9, 0.2], [1.9, 0.3, 1.4, 0.2], 0.6, 30.0, 0.9, law=law)
    else:
        import jax
        from jaxpallet.model.task import joint_boundary
        from jaxpallet.motion.polynomial import law_index
        from jaxpallet.plan.assess import polynomial_measures
        spec = from_config(jp.PalletSpec, {"layers": 1, "rows": 1, "columns": 2}, "pallet")
        move = jp.transfers(robot, spec, CellSpec())[0][0]
        q0, qf = joint_boundary(robot, move.task)
        for law in ("poly345", "poly4567"):
            for bump in (jnp.zeros(4), jnp.array([0.0, 0.05, -0.08, 0.0])):
                for cell in (None, move.cell.arrays()):
                    m = polynomial_measures(robot, q0, qf, move.task.duration, move.task.payload, jnp.asarray(0.9),
                                            law_index(law), samples=300, dense=1800, bump=bump, cell=cell)
                    jax.block_until_ready(m)
    wall = time.perf_counter() - t0
print("FIRST " + json.dumps({"wall_s": wall, "compile_s": log.compile_s, "trace_s": log.trace_s, "programs": log.programs}))
"""

CASES = ("segments", "polynomial measures")


def one(checkout: Path, case: str) -> dict:
    """One case in a fresh process of ``checkout`` with an empty cache."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "JAXPALLET_CACHE": cache, "PYTHONPATH": str(checkout)}
        done = subprocess.run([sys.executable, "-c", CASE, case], cwd=checkout, env=env, capture_output=True, text=True, check=True)
    return json.loads(next(line for line in done.stdout.splitlines() if line.startswith("FIRST "))[6:])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old", type=Path, help="another checkout to compare with (interleaved)")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    sides = {"this": ROOT} | ({"old": args.old.resolve()} if args.old else {})
    rows = {(case, side): [] for case in CASES for side in sides}
    for _ in range(args.repeats):
        for case in CASES:
            for side, checkout in sides.items():
                rows[case, side].append(one(checkout, case))
    print(f"first calls, a fresh process and an empty cache each, median of {args.repeats}")
    print("| case | checkout | wall s | compile s | trace s | programs |\n|---|---|---:|---:|---:|---:|")
    table = []
    for (case, side), runs in rows.items():
        med = {k: statistics.median(r[k] for r in runs) for k in ("wall_s", "compile_s", "trace_s", "programs")}
        table.append({"case": case, "checkout": side, **med, "runs": runs})
        print(f"| {case} | {side} | {med['wall_s']:.2f} | {med['compile_s']:.2f} | {med['trace_s']:.2f} | {med['programs']:g} |")
    if args.out:
        args.out.write_text(json.dumps(table, indent=1) + "\n")


if __name__ == "__main__":
    main()
