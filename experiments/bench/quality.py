"""Search quality: every preset's answer against the best-known energy of the same problem.

    .venv/bin/python experiments/bench/quality.py --task paper --orders 8 20 50 --limits none default
    .venv/bin/python experiments/bench/quality.py --task heavy --presets best gradient
    .venv/bin/python experiments/bench/quality.py --start 1.5 0 0.6 0 --end 0 1.5 0.9 0 --duration 2.5 --payload 60

Each preset runs as ``jaxpallet.optimize`` runs it (from the better polynomial path, the
dense check and its tightenings after), on the order's default grid (max(1000, 8 M)
samples), under no limits or the robot's default ones. The table gives the exact energy,
the gap to jaxpallet/best_known.csv (an answer below the table's entry lowers
the entry: ``--no-update`` keeps it), whether the answer is within the limits, the run time
(s, compiling excluded: the compilation cache warm) and the compile time. ``ipopt`` (with
cyipopt installed) is experiments/bench/ipopt_peer.py's solver on the same problem.
The results are also written as JSON (``--out``); ``--summary FILE ...`` prints one table
per task from such files, every gap against the table as it is then.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from common import machine

import jaxpallet as jp
from jaxpallet.plan import best_known

PRESETS = ("best", "gradient", "hybrid", "cma", "ga_paper")


def task_of(args) -> jp.Task:
    if args.start is None:
        return jp.load_task(args.task)
    settings = {"name": args.task, "start": args.start, "end": args.end, "duration": args.duration, "payload": args.payload}
    return jp.task_from_config(settings)


def run_preset(robot, task, M: int, limits, preset: str) -> dict:
    """One preset on one problem: energy, feasibility, times, gap."""
    if preset == "ipopt":
        from ipopt_peer import TooLarge, solve

        try:
            return solve(robot, task, M, limits)
        except TooLarge as e:
            return {"energy_J": float("nan"), "feasible": False, "run_s": float("nan"), "compile_s": 0.0, "skipped": str(e)}
    t0 = time.perf_counter()
    r = jp.optimize(robot, task, M=M, search=preset, limits=limits)
    wall = time.perf_counter() - t0
    return {
        "energy_J": r.total,
        "feasible": r.feasible,
        "run_s": r.record.time.run_s,
        "wall_s": wall,
        "compile_s": r.record.time.compile_s,
        "programs": r.record.time.programs,
        "evaluations": r.record.search_info.evaluations,
        "portfolio_choice": r.record.search_info.portfolio_choice,
        "z": r.z,
    }


def summary(robot, files: list[Path]) -> None:
    """One table per task from result files, every gap against the table as it is now
    (an entry lowered after a row was written makes that row's gap larger)."""
    rows = [r for f in files for r in json.loads(Path(f).read_text())]
    presets = list(dict.fromkeys(r["preset"] for r in rows))
    for task_name in dict.fromkeys(r["task"] for r in rows):
        task = jp.load_task(task_name)
        print(f"\n{task_name}: energy J (gap to the best known, run s)")
        print("| limits | M | best known | " + " | ".join(presets) + " |")
        print("|---|---:|---:|" + "---:|" * len(presets))
        for lim, M in dict.fromkeys((r["limits"], r["M"]) for r in rows if r["task"] == task_name):
            limits = jp.limits_spec(lim if lim == "none" else None)
            entry = best_known.read_table().get(best_known.problem_key(robot, task, M, max(1000, 8 * M), limits))
            cells = []
            for preset in presets:
                r = next((r for r in rows if (r["task"], r["limits"], r["M"], r["preset"]) == (task_name, lim, M, preset)), None)
                if r is None or "skipped" in r:
                    cells.append("" if r is None else "not run")
                    continue
                gap = "" if entry is None else f"{100.0 * (r['energy_J'] / entry.energy_J - 1.0):+.3f}%, "
                outside = "" if r["feasible"] or lim == "none" else " OUTSIDE the limits"
                cells.append(f"{r['energy_J']:.2f} ({gap}{r['run_s']:.1f} s){outside}")
            known = "" if entry is None else f"{entry.energy_J:.3f}"
            print(f"| {lim} | {M} | {known} | " + " | ".join(cells) + " |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="paper", help="a task config name (configs/task/), or the name of --start/--end")
    ap.add_argument("--start", type=float, nargs=4)
    ap.add_argument("--end", type=float, nargs=4)
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--payload", type=float, default=0.0)
    ap.add_argument("--orders", type=int, nargs="+", default=[8, 20, 50])
    ap.add_argument("--limits", nargs="+", default=["none", "default"], choices=("none", "default"))
    ap.add_argument("--presets", nargs="+", default=list(PRESETS))
    ap.add_argument("--no-update", action="store_true", help="never lower the best-known table")
    ap.add_argument("--out", default=None, help="JSON results (default: experiments/results/quality_<task>.json)")
    ap.add_argument("--summary", type=Path, nargs="+", help="only print the tables of these result files, gaps against the table now")
    args = ap.parse_args()
    if args.summary:
        summary(jp.load_robot(), args.summary)
        return
    robot, task = jp.load_robot(), task_of(args)
    out = Path(args.out or f"experiments/results/quality_{task.name}.json")
    rows = json.loads(out.read_text()) if out.exists() else []
    print(f"machine: {machine()}; task {task.name}; best-known table {best_known.table_path()}")
    for lim in args.limits:
        limits = jp.limits_spec(lim if lim == "none" else None)
        for M in args.orders:
            samples = max(1000, 8 * M)
            print(f"\n{task.name}, limits {lim}, M = {M} ({samples} samples)")
            print("| search | total J | gap to best known | within limits | run s | compile s | kept |")
            print("|---|---:|---:|---|---:|---:|---|")
            for preset in args.presets:
                r = run_preset(robot, task, M, limits, preset)
                if "skipped" in r:
                    print(f"| {preset} | not run: {r['skipped']} | | | | | |", flush=True)
                    continue
                if (r["feasible"] or lim == "none") and not args.no_update:  # with no limits enforced every answer counts
                    best_known.propose(robot, task, M, samples, limits, r["energy_J"], r["z"], f"preset {preset}")
                entry = best_known.read_table().get(best_known.problem_key(robot, task, M, samples, limits))
                gap = None if entry is None else 100.0 * (r["energy_J"] / entry.energy_J - 1.0)
                row = {k: v for k, v in r.items() if k != "z"} | {"task": task.name, "limits": lim, "M": M, "preset": preset}
                row["gap_pct"] = gap
                rows = [x for x in rows if (x["task"], x["limits"], x["M"], x["preset"]) != (task.name, lim, M, preset)] + [row]
                gap_text = "" if gap is None else f"{gap:+.3f}%"
                print(f"| {preset} | {r['energy_J']:.3f} | {gap_text} | {'yes' if r['feasible'] else 'no'} | {r['run_s']:.1f} | "
                      f"{r['compile_s']:.1f} | {r.get('portfolio_choice', '')} |", flush=True)  # fmt: skip
                out.write_text(json.dumps(rows, indent=1, default=float))


if __name__ == "__main__":
    main()
