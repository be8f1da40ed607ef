"""Long-effort searches that set the best-known energies (jaxpallet/best_known.csv).

    .venv/bin/python experiments/bench/best_known.py --task paper --limits none --orders 3 4 5 8 20 50
    .venv/bin/python experiments/bench/best_known.py --task heavy --limits default --orders 8 20 50 --effort 2
    .venv/bin/python experiments/bench/best_known.py --task paper --limits none --cross

For every order M, several searches with far more effort than any preset, each a candidate:

- *cold* (M <= 52): L-BFGS (memory 200) from the 3-4-5 path through a long continuation,
  smoothing widths from 100 down to 0.01 in 20 geometric stages of ``3000 x effort`` steps;
- *warm*: the best-known optimum of the nearest lower order held for the same task and
  limits, embedded exactly into M, through the continuation's last 10 stages (1 to 0.01);
- *CMA-ES* (M <= 20): CMA-ES (population 100, 1000 generations, σ0 0.15) from the 3-4-5 path
  with two seeds, each followed by the warm schedule.
- *the incumbent*: the table's own entry, refined again by the warm schedule.

The lowest exact energy within the limits (the dense check, when limits are enforced) is
offered to the table (:func:`jaxpallet.plan.best_known.propose`) for the order's default grid
(max(1000, 8 M) samples) and for the sweep's report grid (4800 samples): an entry is only
ever lowered. Every candidate is printed with its energy and time; the table of what changed
is printed at the end. Rerunning costs the same and can only lower the table.

``--cross`` searches nothing: it offers what the table holds to the table's other entries
of the task and limits (each on both grids, checked as above): every entry's vector on the
other grid of its order, every lower order's embedded exactly into each higher one (the
family of M holds that of M - 1: no entry should be above a lower order's), and with
``--limits none`` the default limits' vectors too (a motion within the limits is a motion).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import jax.numpy as jnp
import numpy as np
from common import machine

import jaxpallet as jp
from jaxpallet.motion.fourier import embed, make_family, n_free, samples_for_order
from jaxpallet.plan import best_known

SWEEP_GRID = 4800
COLD_MAX_ORDER = 52
"""Above this order the cold continuation is left out: at M = 600 it takes 20 minutes here,
and from the 3-4-5 path it ends higher than a lower order's optimum carried up (the best
preset's from_order_40 member is built on the same finding)."""


def schedule(first: float, last: float, stages: int, steps: int) -> jp.RefineSpec:
    widths = tuple(float(w) for w in np.geomspace(first, last, stages))
    return jp.RefineSpec(sign_widths=widths, abs_widths=widths, iterations=steps, memory=200, tolerance=1e-10, al_rounds=3)


def task_of(args) -> jp.Task:
    task = jp.load_task(args.task)
    return task


def embedded(robot, task, problem, M_low: int, z_low: np.ndarray, limits) -> np.ndarray:
    """A lower order's flat decision vector carried exactly into ``problem``'s family."""
    small = make_family(M_low, float(task.duration), bucket=problem.family.bucket, zero_jerk=limits.zero_jerk)
    K = problem.family.dim_per_joint
    z = np.asarray(z_low).reshape(3, -1)
    z = np.pad(z, ((0, 0), (0, K - z.shape[1])))
    return np.asarray(embed(small, problem.family, jnp.asarray(z), problem.q0[:3], problem.qf[:3])).reshape(-1)


def lower_entry(robot, task, limits, M: int):
    """The held entry of the highest order below M for this task and limits (default grids)."""
    table = best_known.read_table()
    found = []
    for m in range(M - 1, 2, -1):
        key = best_known.problem_key(robot, task, m, samples_for_order(m), limits)
        if key in table:
            found.append((m, table[key]))
            break
    return found[0] if found else None


def candidates(robot, task, problem, limits, M: int, effort: float):
    """(name, start, search) for every long-effort search of order M."""
    steps = int(3000 * effort)
    cold = jp.SearchSpec(name="cold", strategy="none", refine=schedule(100.0, 0.01, 20, steps))
    warm = jp.SearchSpec(name="warm", strategy="none", refine=schedule(1.0, 0.01, 10, steps))
    z345 = np.asarray(jp.polynomial_start(robot, task, problem))
    out = [("cold 3-4-5", z345, cold)] if M <= COLD_MAX_ORDER else []
    low = lower_entry(robot, task, limits, M)
    if low is not None:
        out.append((f"warm from M = {low[0]}", embedded(robot, task, problem, low[0], best_known.vector(low[1]), limits), warm))
    key = best_known.problem_key(robot, task, M, problem.grid.size, limits)
    held = best_known.read_table().get(key)
    if held is not None:
        out.append(("incumbent", np.asarray(best_known.vector(held)), warm))
    if M <= 20:
        cma = jp.SearchSpec(name="cma", strategy="auto_cma", population_size=100, max_generations=1000, stall_generations=300,
                            function_tolerance=1e-7, init_std=0.15, progress_every=0, refine=warm.refine)  # fmt: skip
        out += [(f"CMA-ES seed {s}", z345, dataclasses.replace(cma, name=f"cma{s}")) for s in (0, 1)]
    return out


def offer(robot, task, limits, M: int, z: np.ndarray, method: str) -> list[str]:
    """Offer z to the table on the default grid and the sweep's report grid."""
    changed = []
    for samples in sorted({samples_for_order(M), SWEEP_GRID}):
        problem = jp.make_problem(robot, task, M, samples=samples, limits=limits)
        held = best_known.read_table().get(best_known.problem_key(robot, task, M, samples, limits))
        energy = float(jp.total_energy(problem, jnp.asarray(z)))
        if held is not None and energy >= held.energy_J * (1.0 - best_known.GAIN):  # (rounding: not worth the dense check)
            continue
        if limits != jp.limits_spec("none") and not jp.feasibility(problem, z, limits).feasible:
            continue
        if best_known.propose(robot, task, M, samples, limits, energy, z, method):
            changed.append(f"M = {M}, {samples} samples: {energy:.4f} J")
    return changed


def cross(robot, task, limits) -> list[str]:
    """``--cross``: the table's vectors offered to its other entries (module docstring)."""
    labels = {best_known.limits_label(limits)} | ({"default"} if limits == jp.limits_spec("none") else set())
    held = [e for e in best_known.read_table().values() if e.task == task.name and e.limits in labels]
    changed = []
    for M in sorted({e.M for e in held if e.limits == best_known.limits_label(limits)}):
        problem = jp.make_problem(robot, task, M, limits=limits)
        for e in (e for e in held if e.M <= M):
            z = best_known.vector(e)
            z = z if e.M == M else embedded(robot, task, problem, e.M, z, limits)
            changed += offer(robot, task, limits, M, z, f"the table's M = {e.M}, {e.samples} samples, {e.limits} limits ({e.method[:40]})")
    return changed


def run_order(robot, task, limits, M: int, effort: float, seed: int = 0) -> list[str]:
    problem = jp.make_problem(robot, task, M, limits=limits)
    best = None
    for name, z0, spec in candidates(robot, task, problem, limits, M, effort):
        t0 = time.perf_counter()
        found = jp.run_method(spec, problem, z0, seed=seed + (1 if "seed 1" in name else 0))
        check = jp.feasibility(problem, found.z, limits)
        energy = float(jp.total_energy(problem, jnp.asarray(found.z)))
        ok = check.feasible or limits == jp.limits_spec("none")
        print(f"  M = {M:3d} {name:22s} {energy:10.4f} J  {'within the limits' if ok else 'OUTSIDE ' + check.worst.limit}  "
              f"{time.perf_counter() - t0:6.1f} s", flush=True)  # fmt: skip
        if ok and (best is None or energy < best[0]):
            best = (energy, found.z, name)
    if best is None:
        return []
    method = f"long effort x{effort:g}: {best[2]} (L-BFGS m200 continuation)"
    return offer(robot, task, limits, M, best[1], method)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="paper", help="a task config name (configs/task/)")
    ap.add_argument("--limits", default="none", choices=("none", "default"))
    ap.add_argument("--orders", type=int, nargs="+", default=[])
    ap.add_argument("--cross", action="store_true", help="offer the table's vectors to its other entries; no search")
    ap.add_argument("--effort", type=float, default=1.0, help="steps per stage: 3000 x effort")
    args = ap.parse_args()
    robot, task = jp.load_robot(), task_of(args)
    limits = jp.limits_spec("none" if args.limits == "none" else None)
    print(f"machine: {machine()}; task {task.name}; limits {args.limits}; effort {args.effort:g}; table {best_known.table_path()}")
    changed = cross(robot, task, limits) if args.cross else []
    for M in sorted(args.orders):
        changed += run_order(robot, task, limits, M, args.effort)
        print(f"M = {M}: {n_free(M) * 3} free values; table now {len(best_known.read_table())} entries", flush=True)
    print("\nlowered or added:\n" + ("\n".join(changed) if changed else "nothing"))


if __name__ == "__main__":
    main()
