"""What the clearance's gradient costs a search: a pallet move's fresh continuation with
the cell, two ways, in one process.

    .venv/bin/python experiments/bench/clearance.py [--moves L05-C06-loaded ...] [--repeats 2] [--json out.json]

The same refinement (``configs/refine/pallet_fresh.yaml`` on 300 midpoint cells, the
default pallet's stack as it stands when the move runs, the plan's limits, from the better
polynomial path) of each move, with the clearance row of the search's constraints
(``search/objective._clearance_row``: the least clearance at every third sample) taken

- **every**: as ``jnp.min`` of :func:`jaxpallet.model.geometry.clearances`
  (``_clearance_row(..., gradient=False)``, what values alone use), whose gradient runs
  through every obstacle and the floor (the refinement's way before ``nearest_clearance``);
- **nearest**: by :func:`jaxpallet.model.geometry.nearest_clearance` (what the refinement
  runs): the same value, the gradient of the nearest alone.

Both programs are compiled first; then the moves run in turn, the two ways interleaved
(every, nearest, nearest, every per repeat). Printed: the median milliseconds an
evaluation of each way, their ratio, and each move's answer both ways (the values are the
same, the gradients equal to rounding, so a long refinement may end elsewhere).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import machine
from pallet import pattern

import jaxpallet.search.objective as objective
from jaxpallet.cell.transfers import FRESH, PlanningSpec, WarmMoves
from jaxpallet.cli import compose_config
from jaxpallet.model.drive import EnergySpec
from jaxpallet.model.limits import limits_from_config
from jaxpallet.plan.runs import make_plan
from jaxpallet.search.problem import for_one
from jaxpallet.search.refine import engine_settings, refine_program, schedule
from jaxpallet.spec import from_config, plain

MOVES = ["L05-C06-loaded", "L05-C01-loaded", "L04-C03-loaded", "L05-C08-return", "L03-C05-loaded", "L05-C04-loaded"]


def fresh_calls(keys: list[str]):
    """The fresh continuation's call of each move of the default pallet (experiment=pallet_fast)."""
    cfg = compose_config(["experiment=pallet_fast"])
    robot, moves, _ = pattern([], "pallet_fast")
    planning = from_config(PlanningSpec, cfg.get("planning"), "planning")
    energy = from_config(EnergySpec, cfg.get("energy"), "energy")
    plan = make_plan("pallet", plain(cfg.trajectory), plain(cfg.search), 0, limits_from_config(cfg.get("limits")), energy)
    warm = WarmMoves(robot, plan, (), planning)
    by_key = {m.key: m for m in moves}
    return [warm.fresh_call(by_key[k]) for k in keys]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--moves", nargs="+", default=MOVES)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    calls = fresh_calls(args.moves)
    programs, nearest_row = {}, objective._clearance_row
    every_row = lambda problem, q, gradient=True: nearest_row(problem, q, gradient=False)
    for way, row in (("every", every_row), ("nearest", nearest_row)):
        objective._clearance_row = row  # (traced now: each program keeps its own row)
        programs[way] = jax.jit(refine_program(*engine_settings(FRESH)))
        c = calls[0]
        jax.block_until_ready(programs[way](for_one(c.coarse), jnp.asarray(c.starts[0]), schedule(FRESH)))
    objective._clearance_row = nearest_row
    runs = {"every": [], "nearest": []}
    for _ in range(args.repeats):
        for way in ("every", "nearest", "nearest", "every"):
            for key, c in zip(args.moves, calls, strict=True):
                t = time.perf_counter()
                r = jax.block_until_ready(programs[way](for_one(c.coarse), jnp.asarray(c.starts[0]), schedule(FRESH)))
                seconds = time.perf_counter() - t
                runs[way].append(
                    {
                        "move": key,
                        "s": seconds,
                        "evaluations": int(r.evaluations),
                        "energy": float(r.best_energy),
                        "violation": float(r.best_violation),
                    }
                )
    ms = {way: float(np.median([1e3 * x["s"] / x["evaluations"] for x in runs[way]])) for way in runs}
    order = f"{args.repeats} x (every, nearest, nearest, every)"
    print(f"{machine()}; the fresh continuation (pallet_fresh, 300 cells) of {len(calls)} moves of the default pallet, {order}")
    print("| clearance gradient | ms an evaluation (median) | seconds in all |")
    print("|---|---:|---:|")
    for way in runs:
        print(f"| {way} | {ms[way]:.3f} | {sum(x['s'] for x in runs[way]):.1f} |")
    print(f"nearest / every: {ms['nearest'] / ms['every']:.3f}")
    print("| move | every: J (evaluations) | nearest: J (evaluations) | nearest vs every |")
    print("|---|---:|---:|---:|")
    for a, b in zip(runs["every"][: len(calls)], runs["nearest"][: len(calls)], strict=True):
        change = 100 * (b["energy"] / a["energy"] - 1)
        print(f"| {a['move']} | {a['energy']:.4f} ({a['evaluations']}) | {b['energy']:.4f} ({b['evaluations']}) | {change:+.3f}% |")
    if args.json:
        Path(args.json).write_text(json.dumps({"machine": machine(), "ms_per_evaluation": ms, "runs": runs}, indent=1))


if __name__ == "__main__":
    main()
