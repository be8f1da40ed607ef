"""Cold continuations from the 3-4-5 path at one order with longer stages (more L-BFGS steps
per width): which basin they end in, at what cost; the lowest answer is offered to the
best-known table (as experiments/bench/best_known.py offers its own).

    .venv/bin/python experiments/results/sweep_full/probes/long_stages.py 20 default 12:12:1500:1500 12:6:6000:1500

A variant ``n:k:s1:s2`` is the geometric continuation 100 -> 0.01 in n stages (L-BFGS,
memory 200, tolerance 1e-10, 3 augmented-Lagrangian rounds a stage under limits) on the
presets' grid (max(300, 4 M) samples), its first k stages of s1 steps and the rest of s2
(two refinements one after the other: the multipliers restart at stage k). The energy is
the exact one on the sweep's report grid (4800 samples), checked within the limits there.
"""

import dataclasses
import sys
import time
from pathlib import Path

import jax.numpy as jnp
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "bench"))
from best_known import offer, schedule

import jaxpallet as jp

M, label = int(sys.argv[1]), sys.argv[2]
robot, task = jp.load_robot(), jp.load_task("paper")
limits = jp.limits_spec(label)
problem = jp.make_problem(robot, task, M, samples=max(300, 4 * M), limits=limits)
report = jp.make_problem(robot, task, M, samples=4800, limits=limits)


def search(widths, steps: int) -> jp.SearchSpec:
    """The long-effort schedule of best_known.py (L-BFGS m200, tolerance 1e-10) on these widths."""
    refine = dataclasses.replace(schedule(100.0, 0.01, 2, steps), sign_widths=widths, abs_widths=widths)
    return jp.SearchSpec(name="long", strategy="none", refine=refine)


best = None
print(f"M = {M}, limits {label}: variant, exact energy on 4800 samples J, within the limits, seconds, evaluations")
for variant in sys.argv[3:]:
    n, k, s1, s2 = (int(x) for x in variant.split(":"))
    widths = tuple(float(w) for w in np.geomspace(100.0, 0.01, n))
    z, evaluations, t0 = np.asarray(jp.polynomial_start(robot, task, problem)), 0, time.perf_counter()
    for part, steps in ((widths[:k], s1), (widths[k:], s2)):
        if part:
            found = jp.run_method(search(part, steps), problem, z, seed=0)
            z, evaluations = np.asarray(found.z), evaluations + found.info.evaluations
    seconds = time.perf_counter() - t0
    energy = float(jp.total_energy(report, jnp.asarray(z)))
    ok = label == "none" or jp.feasibility(report, z, limits).feasible
    print(f"  {variant:16s} {energy:9.3f} {ok!s:5s} {seconds:6.1f} {evaluations:7d}", flush=True)
    if ok and (best is None or energy < best[0]):
        best = (energy, z, variant)
if best is not None:
    changed = offer(robot, task, limits, M, best[1], f"long stages {best[2]} (n:k:s1:s2; L-BFGS m200, continuation 100..0.01)")
    print("lowered:", "; ".join(changed) if changed else "nothing")
