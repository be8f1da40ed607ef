"""The online planner's latency and quality: ``Planner.plan`` on random moves of the default
pallet, against ``jaxpallet.optimize`` with the best preset on the same moves.

    .venv/bin/python experiments/bench/online.py [--moves 200] [--outside 20] [--atlas jaxpallet/atlas_default.npz]

The atlas is the default one (configs/atlas/default.yaml), read from ``--atlas`` or built
there first (experiment=atlas does the same; an interrupted build resumes). The moves, drawn
with a fixed seed: from the approach point above the pick to the approach point above a
place pose drawn uniformly inside the default pallet's volume (a case centre: at least
half a case from the pallet's edges; tool yaw too), payload
uniform in 0 to 120 kg, T = 3 s; ``--outside`` more moves to places outside the atlas's
region (beside the pallet) show the fallback; last, the default pallet's 40 loaded transfers,
each with its partly built stack as ``obstacles=`` (against ``optimize`` with the same
cell: the pallet benchmark's references, ``--pallet-reference``). Programs are compiled by a first call before
the timing. Per call: the wall time and its stages (settings and inverse kinematics,
warm-start lookup, refinement, assessment and dense check, record; the full search where
it fell back), whether the answer is within the limits on the dense grid, how it started,
and its energy against the best preset's on the same move (those references are kept in
``--reference`` and read back on a rerun). A call refines its candidates side by side on
the cores (``--threads``); the first pass also gives each move, right after, to a planner
that refines them on ``--beside-threads`` threads (1: in turn), so that the two times are
taken under the same load on a shared machine.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np
from common import machine
from pallet import pattern
from pallet import references as pallet_references

import jaxpallet as jp
from jaxpallet.cell.detour import clears
from jaxpallet.io.stores import RunStore

PICK = np.array([0.0, 1.9, 1.1, 0.0])
VOLUME = (np.array([1.45, -0.25, 0.7]), np.array([2.35, 0.25, 1.7]))  # approach points above the case centres of the pallet's volume
OUTSIDE = (np.array([0.9, 0.6, 0.7]), np.array([1.5, 1.2, 1.4]))  # beside the pallet, still reachable
STAGES = ("setup_s", "lookup_s", "refine_s", "check_s", "record_s")


def moves(n: int, box, seed: int) -> list[tuple[np.ndarray, np.ndarray, float]]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        end = np.append(rng.uniform(*box), rng.uniform(-np.pi, np.pi))
        out.append((PICK, end, float(rng.uniform(0.0, 120.0))))
    return out


def reference(robot, move, store: RunStore, key: str) -> float:
    """The best preset's energy on a move (kept in ``store``)."""
    found = store.load(key, with_z=False)
    if found is not None:
        return found[0].total
    task = jp.task_from_config({"name": key, "start": move[0], "end": move[1], "duration": 3.0, "payload": move[2]})
    r = jp.optimize(robot, task, M=8, search="best")
    store.save(key, "best", r.record, r.z)
    return r.total


def percentile(x, q):
    return float(np.percentile(np.asarray(x), q)) if len(x) else float("nan")


def call(planner, robot, move, store, key: str) -> dict:
    """One ``Planner.plan`` call: its time, stages, verdict and gap to the best preset."""
    t0 = time.perf_counter()
    r = planner.plan(move[0], move[1], payload=move[2], duration=3.0)
    wall = time.perf_counter() - t0
    e_ref = reference(robot, move, store, key)
    info = r.record.search_info
    row = {"wall_s": wall, **dataclasses.asdict(planner.last), "feasible": r.feasible, "energy_J": r.total, "reference_J": e_ref}
    return row | {"gap_pct": 100 * (r.total / e_ref - 1), "started_from": info.started_from, "served": info.served,
                  "fallback": info.fallback.name.lower(), "expected_gap_pct": info.expected_gap_pct}  # fmt: skip


def run(planner, robot, cases, store, tag: str, beside=None) -> dict:
    """One pass of ``Planner.plan`` over ``cases``: per call its time, stages, verdict and
    gap to the best preset; the pass's summary. ``beside``: another planner given each
    move right after this one (the same machine's load for both), its pass under "beside"."""
    rows, other = [], []
    for i, move in enumerate(cases):
        rows.append(call(planner, robot, move, store, f"{tag}{i:03d}"))
        if beside is not None:
            other.append(call(beside, robot, move, store, f"{tag}{i:03d}"))
    out = summary(planner, rows)
    if beside is not None:
        out["beside"] = summary(beside, other)
    return out


def summary(planner, rows: list[dict]) -> dict:
    """A pass's rows and summary."""
    walls = [r["wall_s"] for r in rows]
    gaps = [r["gap_pct"] for r in rows]
    summary = {
        "moves": len(rows),
        "median_ms": 1e3 * percentile(walls, 50),
        "p95_ms": 1e3 * percentile(walls, 95),
        "max_ms": 1e3 * max(walls),
        "over_deadline": sum(r["total_s"] > r["deadline_s"] for r in rows),
        "served": {v: sum(r["served"] == v for r in rows) for v in sorted({r["served"] for r in rows})},
        "polynomial_fallbacks": sum(r["fallback"] == "polynomial" for r in rows),
        "queued": planner.pending,
        "all_within_limits": all(r["feasible"] for r in rows),
        "gap_median_pct": percentile(gaps, 50),
        "gap_p95_pct": percentile(gaps, 95),
        "gap_worst_pct": max(gaps),
        "stages_median_ms": {k: 1e3 * percentile([r[k] for r in rows], 50) for k in STAGES},
    }
    return {"summary": summary, "rows": rows}


def stack_moves() -> list:
    """The default pattern's loaded transfers (``experiment=pallet``, as the pallet benchmark
    builds them): from the approach point above the pick to the one above each case's place,
    carrying the case, each with its cell (the board, the conveyor, the cell's boxes and the
    cases placed before it: a partly built stack)."""
    return [m for m in pattern([])[1] if m.leg == "loaded"]


def run_stack(planner, robot, transfers, store: RunStore) -> dict:
    """The loaded transfers served with their stacks (``obstacles=``): per call its time,
    stages, verdict, whether it clears the stack, and its gap to ``jaxpallet.optimize``
    with the same cell (the pallet benchmark's references, kept in ``store``)."""
    rows = []
    for m in transfers:
        task = m.task
        t0 = time.perf_counter()
        r = planner.plan(task.start, task.end, payload=float(task.payload), duration=float(task.duration), name=m.key, obstacles=m.cell)
        wall = time.perf_counter() - t0
        e_ref = pallet_references(robot, [m], store, "")[m.key]
        info = r.record.search_info
        rows.append({"wall_s": wall, **dataclasses.asdict(planner.last), "feasible": r.feasible, "clears": clears(r.record),
                     "energy_J": r.total, "reference_J": e_ref, "gap_pct": 100 * (r.total / e_ref - 1), "move": m.key,
                     "started_from": info.started_from, "served": info.served, "fallback": info.fallback.name.lower(),
                     "expected_gap_pct": info.expected_gap_pct})  # fmt: skip
    out = summary(planner, rows)
    out["summary"]["all_clear"] = all(r["clears"] for r in rows)
    return out


def improve(planner) -> dict:
    """What the planner learns between the passes: the rejected moves by the full search
    (off the caller's path; here in the foreground, timed)."""
    t0, n = time.perf_counter(), planner.pending
    planner.improve()
    return {"moves_learnt": n, "seconds": time.perf_counter() - t0}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--moves", type=int, default=200)
    ap.add_argument("--outside", type=int, default=20)
    ap.add_argument("--atlas", default="jaxpallet/atlas_default.npz")
    ap.add_argument("--deadline-ms", type=float, default=150.0)
    ap.add_argument("--refined", type=int, default=2, help="candidates refined per call")
    ap.add_argument("--threads", type=int, default=None, help="threads a call refines its candidates on (default: one a core)")
    ap.add_argument("--beside-threads", type=int, default=1, help="a second planner with this many threads, given each move of the "
                    "first pass right after the first planner (the same load for both; 0: none)")  # fmt: skip
    ap.add_argument("--reference", default="experiments/results/online_reference")
    ap.add_argument("--out", default="experiments/results/online.json")
    ap.add_argument("--pallet-reference", default="experiments/results/pallet_reference/cell",
                    help="the pallet benchmark's references with the cell (experiments/bench/pallet.py), for the stack pass")  # fmt: skip
    ap.add_argument("--references-only", action="store_true", help="compute the best preset's references, then stop")
    ap.add_argument("--shard", default="0/1", help="K/N: with --references-only, every N-th move from the K-th (parallel processes)")
    args = ap.parse_args()
    robot = jp.load_robot()
    path = Path(args.atlas)
    if not path.exists() and not args.references_only:
        print(f"building the default atlas into {path} ...", flush=True)
        jp.build_atlas(robot, folder=path.with_suffix(""), progress=print).save(path)
    store = RunStore(Path(args.reference))
    if args.references_only:
        k, n = (int(x) for x in args.shard.split("/"))
        for tag, cases in (("in", moves(args.moves, VOLUME, 0)), ("out", moves(args.outside, OUTSIDE, 1))):
            for i, move in list(enumerate(cases))[k::n]:
                print(f"reference {tag}{i:03d}: {reference(robot, move, store, f'{tag}{i:03d}'):.3f} J", flush=True)
        return
    atlas = jp.load_atlas(path)
    planner = jp.Planner(robot, M=8, atlas=atlas, deadline_ms=args.deadline_ms, refined=args.refined, threads=args.threads)
    beside = None
    if args.beside_threads:
        beside = jp.Planner(
            robot, M=8, atlas=atlas, deadline_ms=args.deadline_ms, refined=args.refined, threads=args.beside_threads, learn=False
        )
    built = f"its nodes solved in {atlas.built_s:.0f} s" if atlas.built_s > 0 else "its build time not recorded"
    print(f"machine: {machine()}; atlas {path}: {len(atlas.energy)} nodes, {built}; a call's candidates refined on "
          f"{planner.threads} thread(s)", flush=True)  # fmt: skip
    for p in (planner, beside):
        if p is not None:
            p.plan(PICK, np.array([1.9, 0.0, 1.2, 0.0]), payload=60.0)  # compile
    inside = moves(args.moves, VOLUME, 0)
    results = {"inside, first pass": run(planner, robot, inside, store, "in", beside)}
    if beside is not None:
        results[f"inside, first pass, {beside.threads} thread(s) (each move right after)"] = results["inside, first pass"].pop("beside")
    learnt = improve(planner)
    results["inside, second pass"] = run(planner, robot, inside, store, "in")
    results["outside"] = run(planner, robot, moves(args.outside, OUTSIDE, 1), store, "out")
    stack = stack_moves()
    planner.plan(stack[0].task.start, stack[0].task.end, payload=float(stack[0].task.payload), obstacles=stack[0].cell)  # compile
    results["loaded transfers of the default pallet, obstacles= its stack"] = run_stack(
        planner, robot, stack, RunStore(Path(args.pallet_reference))
    )
    Path(args.out).write_text(json.dumps({"machine": machine(), "deadline_ms": planner.deadline_ms, "learnt": learnt, **results}, indent=1))
    print(f"\ndeadline {planner.deadline_ms:.0f} ms; between the passes {learnt['moves_learnt']} rejected moves learnt "
          f"by the full search in {learnt['seconds']:.0f} s\n")  # fmt: skip
    print("| moves | calls | median ms | p95 ms | max ms | over deadline | served (verdicts) | polynomial | all within limits "
          "| gap median | gap p95 | gap worst |")  # fmt: skip
    print("|---|---:|---:|---:|---:|---:|---|---:|---|---:|---:|---:|")
    for name, res in results.items():
        s = res["summary"]
        timing = f"{s['median_ms']:.1f} | {s['p95_ms']:.1f} | {s['max_ms']:.0f} | {s['over_deadline']}"
        served = ", ".join(f"{k} {v}" for k, v in s["served"].items())
        gaps = f"{s['gap_median_pct']:+.3f}% | {s['gap_p95_pct']:+.3f}% | {s['gap_worst_pct']:+.3f}%"
        within = "yes" if s["all_within_limits"] else "NO"
        within += "" if "all_clear" not in s else (", all clear" if s["all_clear"] else ", NOT ALL CLEAR")
        print(f"| {name} | {s['moves']} | {timing} | {served} | {s['polynomial_fallbacks']} | {within} | {gaps} |")
    st = results["inside, first pass"]["summary"]["stages_median_ms"]
    print("\nmedian call, first pass, ms: " + ", ".join(f"{k[:-2]} {v:.2f}" for k, v in st.items()))


if __name__ == "__main__":
    main()
