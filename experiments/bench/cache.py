"""Compile time of a job in a first and a second process sharing one persistent
compilation cache (issue: a second ``make run`` compiles under 10% of the first).

Each process runs ``python -m jaxpallet <overrides>`` in-process under listeners on JAX's
own monitoring events: ``backend_compile_duration`` (XLA compiling) and the cache's hits
and misses; the folder is a fresh temporary one unless ``--cache`` names one.

    python experiments/bench/cache.py                       # make run's job (experiment=paper)
    python experiments/bench/cache.py trajectory.M=8 search=gradient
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

PROBE = r"""
import json, sys, time, logging
import jax
totals = {"compile_s": 0.0, "trace_s": 0.0, "lower_s": 0.0, "compiles": 0, "hits": 0, "misses": []}
def on_duration(event, duration, **kw):
    if event == "/jax/core/compile/backend_compile_duration":
        totals["compile_s"] += duration; totals["compiles"] += 1
    elif event == "/jax/core/compile/jaxpr_trace_duration":
        totals["trace_s"] += duration
    elif event == "/jax/core/compile/jaxpr_to_mlir_module_duration":
        totals["lower_s"] += duration
def on_event(event, **kw):
    if event == "/jax/compilation_cache/cache_hits":
        totals["hits"] += 1
class Misses(logging.Handler):
    def emit(self, record):
        msg = record.getMessage()
        if "cache miss" in msg.lower():
            totals["misses"].append(msg[:160])
jax.monitoring.register_event_duration_secs_listener(on_duration)
jax.monitoring.register_event_listener(on_event)
log = logging.getLogger("jax._src.compiler"); log.setLevel(logging.DEBUG); log.addHandler(Misses())
from jaxpallet.cli import main
t0 = time.perf_counter()
try:
    main()  # Hydra reads sys.argv
except SystemExit as exc:
    if exc.code not in (0, None):
        raise
totals["wall_s"] = time.perf_counter() - t0
print("CACHE-PROBE " + json.dumps(totals))
"""


def run_once(overrides: list[str], cache: Path, out: Path) -> dict:
    env = dict(os.environ, JAXPALLET_CACHE=str(cache))
    args = [sys.executable, "-c", PROBE, *overrides, f"output_dir={out}", "resume=false", "figures=false"]
    proc = subprocess.run(args, capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        sys.exit(f"run failed:\n{proc.stderr[-3000:]}")
    line = next(line for line in proc.stdout.splitlines() if line.startswith("CACHE-PROBE "))
    return json.loads(line[len("CACHE-PROBE ") :])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("overrides", nargs="*", default=["experiment=paper"])
    parser.add_argument("--cache", type=Path, default=None, help="cache folder (default: a fresh temporary one)")
    parser.add_argument("--json", type=Path, default=None, help="also write the table's figures here")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        cache = args.cache or Path(tmp) / "xla"
        rows = {}
        for name in ("first", "second"):
            t0 = time.perf_counter()
            rows[name] = run_once(args.overrides, cache, Path(tmp) / name)
            rows[name]["process_s"] = time.perf_counter() - t0
    print(f"job: python -m jaxpallet {' '.join(args.overrides)}   (cache: {'given' if args.cache else 'fresh temporary folder'})")
    print(f"{'process':<8} {'XLA compile s':>14} {'compiles':>9} {'cache hits':>11} {'trace s':>8} {'lower s':>8} {'job wall s':>11}")
    for name, r in rows.items():
        print(
            f"{name:<8} {r['compile_s']:>14.2f} {r['compiles']:>9d} {r['hits']:>11d}"
            f" {r['trace_s']:>8.2f} {r['lower_s']:>8.2f} {r['wall_s']:>11.1f}"
        )
    ratio = rows["second"]["compile_s"] / max(rows["first"]["compile_s"], 1e-12)
    print(f"second run's XLA compile time / first's: {ratio:.3f}   (target <= 0.10)")
    for miss in rows["second"]["misses"][:20]:
        print("  still compiled:", miss)
    if args.json:
        args.json.write_text(json.dumps({"overrides": args.overrides, **rows, "ratio": ratio}, indent=2))


if __name__ == "__main__":
    main()
