"""The first answer, cold: every public entry in a fresh process with an empty compilation cache.

Each entry runs as a new user meets it: a fresh process (``make`` targets: in a fresh clone
of this checkout, their virtualenv created by ``make`` itself), ``JAXPALLET_CACHE`` a new
empty folder, and the wall clock of the whole command (import, set-up and install
included). What was compiled is counted from JAX's own events by every jaxpallet process
of the command (``JAXPALLET_COMPILE_REPORT``, :mod:`jaxpallet._compiles`), cache hits apart.
Per entry: wall s, XLA compile s (summed over processes and threads: it can exceed the
wall), programs compiled, the energy and its gap to the best known (where it has one).

    python experiments/bench/cold.py                           # every entry (about an hour)
    python experiments/bench/cold.py --only optimize planner   # the Python entries
    python experiments/bench/cold.py --out experiments/results/cold.json

Entries, in this order: ``optimize`` at M = 8, 20, 50, 600 with the best preset, limits none
and default; the first ``Planner.plan`` call (the packaged atlas); ``make run``; ``make test``;
``make sweep`` limits off and on. Each row is printed (and written to ``--out``) as it ends.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

OPTIMIZE = r"""
import json, sys, time
t0 = time.perf_counter()
import jaxpallet as jp
M, limits = int(sys.argv[1]), sys.argv[2]
r = jp.optimize(jp.load_robot(), jp.load_task("paper"), M=M, limits=None if limits == "default" else limits)
t = r.record.time
print("COLD " + json.dumps({"energy_J": r.total, "feasible": r.feasible, "gap_pct": None if r.record.gap is None else r.record.gap.gap_pct,
      "in_process_s": time.perf_counter() - t0, "run_s": t.run_s, "choice": r.record.search_info.portfolio_choice}))
"""

PLANNER = r"""
import json, time
t0 = time.perf_counter()
import jaxpallet as jp
planner = jp.Planner(jp.load_robot(), M=8, atlas="default")
t1 = time.perf_counter()
r = planner.plan([0.0, 1.9, 1.1, 0.0], [2.0, 0.1, 1.3, 1.57], payload=70.0, duration=3.0)
print("COLD " + json.dumps({"energy_J": r.total, "feasible": r.feasible, "gap_pct": None, "in_process_s": time.perf_counter() - t0,
      "first_call_s": time.perf_counter() - t1, "started_from": r.record.search_info.started_from}))
"""


def _reports(path: Path) -> dict:
    """The compile counts of every process of a command, summed."""
    total = {"programs": 0, "compile_s": 0.0, "cache_hits": 0, "processes": 0}
    if path.exists():
        for line in path.read_text().splitlines():
            d = json.loads(line)
            total["programs"] += d["programs"]
            total["compile_s"] += d["compile_s"]
            total["cache_hits"] += d["cache_hits"]
            total["processes"] += 1
    return total


def _run(command: list[str], cwd: Path, timeout: float) -> dict:
    cache = Path(tempfile.mkdtemp(prefix="jaxpallet-cold-cache-"))
    report = Path(tempfile.mkdtemp(prefix="jaxpallet-cold-report-")) / "compiles.jsonl"
    env = dict(os.environ, JAXPALLET_CACHE=str(cache), JAXPALLET_COMPILE_REPORT=str(report), PYTHONUNBUFFERED="1")
    t0 = time.perf_counter()
    proc = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    wall = time.perf_counter() - t0
    out = {"wall_s": wall, "returncode": proc.returncode, **_reports(report)}
    for line in proc.stdout.splitlines():
        if line.startswith("COLD "):
            out.update(json.loads(line[5:]))
    if proc.returncode != 0:
        out["tail"] = (proc.stdout + proc.stderr)[-2000:]
    return out


def _clone() -> Path:
    """A fresh clone of this checkout's HEAD (what CI and a new user get)."""
    where = Path(tempfile.mkdtemp(prefix="jaxpallet-cold-clone-"))
    subprocess.run(["git", "clone", "-q", str(ROOT), str(where / "jaxpallet")], check=True)
    return where / "jaxpallet"


def _results_energy(folder: Path, name: str) -> tuple[float | None, float | None]:
    doc = json.loads((folder / "results.json").read_text())
    for r in doc["trajectories"]:
        if r["name"] == name:
            gap = (r.get("best_known") or {}).get("gap_pct")
            return r["energy"]["sum"]["total"], gap
    return None, None


def entries(only: set[str], orders=(8, 20, 50, 600), limit_sets=("none", "default")) -> list[tuple[str, callable]]:
    python = sys.executable
    out = []
    if "optimize" in only:
        for limits in limit_sets:
            for M in orders:
                cmd = [python, "-c", OPTIMIZE, str(M), limits]
                out.append((f"optimize M = {M}, limits {limits}", lambda c=cmd: _run(c, ROOT, 3600)))
    if "planner" in only:
        out.append(("first Planner.plan", lambda: _run([python, "-c", PLANNER], ROOT, 3600)))
    if "make_run" in only:

        def make_run():
            clone = _clone()
            folder = clone / "outputs" / "cold"
            r = _run(["make", "run", f"ARGS=output_dir={folder}"], clone, 7200)
            if r["returncode"] == 0:
                r["energy_J"], r["gap_pct"] = _results_energy(folder, "M0=8 best")
                r["energy_600_J"], r["gap_600_pct"] = _results_energy(folder, "M0=600 best")
            return r

        out.append(("make run (fresh clone, install included)", make_run))
    if "test" in only:
        out.append(("make test (fresh clone, install included)", lambda: _run(["make", "test"], _clone(), 7200)))
    if "sweep" in only:
        for limits in ("none", "default"):

            def sweep(limits=limits):
                clone = _clone()
                return _run(["make", "sweep", f"ARGS=limits={limits} output_dir={clone / 'outputs' / 'sweep'}"], clone, 7200)

            out.append((f"make sweep, limits {limits} (fresh clone)", sweep))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", nargs="*", default=["optimize", "planner", "make_run", "sweep", "test"])
    parser.add_argument("--out", type=Path, default=None, help="write the rows as JSON here")
    parser.add_argument("--orders", type=int, nargs="*", default=[8, 20, 50, 600], help="optimize: these orders")
    parser.add_argument("--limits", nargs="*", default=["none", "default"], help="optimize: these limits")
    args = parser.parse_args()
    rows = []
    print("| entry | wall s | compile s | programs | cache hits | processes | energy J | gap % |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name, fn in entries(set(args.only), args.orders, args.limits):
        r = fn()
        rows.append({"entry": name, **r})
        e = r.get("energy_J")
        g = r.get("gap_pct")
        energy = "" if e is None else f"{e:.2f}"
        gap = "" if g is None else f"{g:+.3f}"
        status = "" if r["returncode"] == 0 else f" (exit {r['returncode']})"
        counts = f"{r['compile_s']:.1f} | {r['programs']} | {r['cache_hits']} | {r['processes']}"
        print(f"| {name}{status} | {r['wall_s']:.1f} | {counts} | {energy} | {gap} |", flush=True)
        if args.out is not None:
            args.out.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
