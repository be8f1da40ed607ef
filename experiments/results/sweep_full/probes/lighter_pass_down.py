"""The pass down above M = 256 re-run from the chain's records with another descend_refine."""

import dataclasses
import itertools
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from jaxpallet.cli import compose_config
from jaxpallet.io.stores import SweepStore
from jaxpallet.jobs.sweep import _specs
from jaxpallet.studies.sweep import SweepRun, descend_order

src, floor, mode = sys.argv[1], int(sys.argv[2]), sys.argv[3]
cfg = compose_config(["experiment=sweep_m", "limits=default", f"output_dir={tempfile.gettempdir()}/probe_pass_down"])
setup, search, sweep, seed, limits, energy = _specs(cfg)
ws = {"cur": None, "two": ((0.05, 0.01), 150), "two100": ((0.05, 0.01), 100), "one": ((0.01,), 150)}[mode]
if ws:
    r = dataclasses.replace(sweep.descend_refine, sign_widths=ws[0], abs_widths=ws[0], iterations=ws[1])
    sweep = dataclasses.replace(sweep, descend_refine=r)
first = {}
lines = [line for line in open(src)]
fp = json.loads(lines[0])["fingerprint"]
tmp = Path(tempfile.gettempdir()) / f"chain_{mode}.jsonl"
seen = set()
out = []
for line in lines:
    M = json.loads(line)["M"]
    if M not in seen:
        seen.add(M)
        out.append(line)
tmp.write_text("".join(out))
done = SweepStore(tmp, fp).load()
run = SweepRun(setup.robot, setup.task, search, sweep, seed, limits=limits, energy=energy)
visited = [M for M in sweep.visited() if M >= floor]
t0 = time.time()
tot = 0.0
for M, above in reversed(list(itertools.pairwise(visited))):
    t = time.time()
    rec = descend_order(run, M, done[above], done[M])
    if rec is not None:
        done[M] = rec
    print(
        M,
        "kept" if rec is None else rec.reached,
        round(float(np.sum(np.asarray(done[M].run.energy.total))), 3),
        round(time.time() - t, 2),
        flush=True,
    )
print("total", round(time.time() - t0, 1))

print("energies", json.dumps({M: float(np.sum(np.asarray(done[M].run.energy.total))) for M in visited}))
