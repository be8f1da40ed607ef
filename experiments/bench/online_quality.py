"""How good the online planner's answers are from an atlas, without a deadline: the same
200 moves as ``online.py`` (seed 0), each planned by ``Planner.plan`` with
``deadline_ms=inf`` (the whole refinement schedule runs: the answer depends on the atlas
and the schedule, not on the machine's speed), against the best preset's energy kept in
``--reference``.

    .venv/bin/python experiments/bench/online_quality.py ATLAS.npz [--iterations 35] [--widths 0.05,0.01] [--refined 2]
    .venv/bin/python experiments/bench/online_quality.py ATLAS.npz --tail 10   # the 10 worst, each refined again from every candidate

``--tail K`` also takes the K worst moves and refines every candidate (10) by a long
continuation (widths 0.3 to 0.01, 300 steps a stage): what is left above the reference then
is a basin none of the atlas's candidates holds, not a refinement cut short.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import online as ob

import jaxpallet as jp
from jaxpallet.io.stores import RunStore


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("atlas")
    ap.add_argument("--iterations", type=int, default=35)
    ap.add_argument("--widths", default="0.05,0.01")
    ap.add_argument("--refined", type=int, default=2)
    ap.add_argument("--candidates", type=int, default=6)
    ap.add_argument("--moves", type=int, default=200)
    ap.add_argument("--tail", type=int, default=0)
    ap.add_argument("--reference", default="experiments/results/online_reference")
    args = ap.parse_args()
    robot = jp.load_robot()
    store = RunStore(Path(args.reference))
    atlas = jp.load_atlas(args.atlas)
    widths = tuple(float(w) for w in args.widths.split(","))
    spec = jp.RefineSpec(sign_widths=widths, abs_widths=widths, iterations=args.iterations, memory=30, tolerance=1e-9, al_rounds=3)
    planner = jp.Planner(
        robot, M=8, atlas=atlas, deadline_ms=np.inf, refine=spec, refined=args.refined, candidates=args.candidates, learn=False
    )
    planner.plan(ob.PICK, np.array([1.9, 0.0, 1.2, 0.0]), payload=60.0)  # compile
    cases = ob.moves(200, ob.VOLUME, 0)[: args.moves]
    rows = []
    for i, move in enumerate(cases):
        t0 = time.perf_counter()
        r = planner.plan(move[0], move[1], payload=move[2], duration=3.0)
        wall = time.perf_counter() - t0
        ref = ob.reference(robot, move, store, f"in{i:03d}")
        rows.append((100 * (r.total / ref - 1), i, r.record.search_info, wall, ref))
    gaps = np.array([row[0] for row in rows])
    print(f"{args.atlas}: {len(atlas.energy)} nodes, {atlas.basins} basins; refinement {args.iterations} steps at widths {widths}, "
          f"{args.refined} of {args.candidates} candidates refined")  # fmt: skip
    evaluations = np.median([row[2].evaluations for row in rows])
    ms = 1e3 * np.median([row[3] for row in rows])
    summary = f"gap median {np.median(gaps):+.3f}%, p95 {np.percentile(gaps, 95):+.3f}%, worst {gaps.max():+.3f}%"
    print(f"{summary}, above 1%: {int(np.sum(gaps > 1))}; evaluations median {evaluations:.0f}, ms median {ms:.1f}")
    if args.tail:
        steps = (0.3, 0.1, 0.03, 0.01)
        full = jp.RefineSpec(sign_widths=steps, abs_widths=steps, iterations=300, memory=200, tolerance=1e-10, al_rounds=3)
        every = jp.Planner(robot, M=8, atlas=atlas, deadline_ms=np.inf, refine=full, candidates=10, refined=10, learn=False)
        for gap, i, info, _, ref in sorted(rows, key=lambda row: -row[0])[: args.tail]:
            move = cases[i]
            task = jp.task_from_config({"start": move[0], "end": move[1], "duration": 3.0, "payload": move[2]})
            predicted = atlas.candidates(task, 1)[1]
            again = every.plan(move[0], move[1], payload=move[2])
            print(f"in{i:03d} end {np.round(move[1][:3], 2).tolist()} {move[2]:.0f} kg: {gap:+.2f}% from {info.started_from}; "
                  f"prediction {100 * (predicted / ref - 1):+.2f}% off; every candidate refined long: "
                  f"{100 * (again.total / ref - 1):+.3f}% from {again.record.search_info.started_from}")  # fmt: skip


if __name__ == "__main__":
    main()
