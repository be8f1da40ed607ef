"""Population-energy throughput of the jit + vmap evaluator, against the machine, the
independent NumPy model and an earlier checkout, with XLA's own cost analysis, all
measured in one run.

    .venv/bin/python experiments/bench/evaluator.py [--repeats 21] [--populations 50 1000] [--orders 8 600]
        [--baseline <checkout>] [--xla-defaults] [--json out.json]

A trajectory-sample is one time sample of one individual's motion through the whole model
(synthesis, inverse dynamics, friction, spring, motor, energy integral). Per case:

- samples/s of ``population_fitness`` compiled as the searches compile it
  (``jaxpallet.search.programs.compiled``, with its XLA options), default chunking,
  median of ``--repeats``, in each precision the checkout has (float32, the searches'
  default, and float64; a checkout before issue 29 has float64 only);
- the same run's NumPy matmul rate (float64 2048², GFLOP/s): a yardstick of the machine,
  and samples/s per GFLOP/s of it;
- flops, transcendentals and bytes accessed per trajectory-sample, from
  ``cost_analysis()`` of the compiled population energy, unchunked (a chunked program
  hides its loop body from the analysis);
- the speed-up over the independent NumPy model (jaxpallet/reference) called one
  trajectory at a time.

``--baseline <checkout>`` runs the same benchmark, in the same run, on the code of an
earlier checkout (``git worktree add /tmp/base <commit>``; a subprocess with
``PYTHONPATH=<checkout>``, run before this code's), and ``--xla-defaults`` on this code
compiled with JAX's default XLA options (``JAXPALLET_XLA_OPTIONS=off``); a last table
gives this code's samples/s over each. The script finds the evaluator under either
package layout (flat before issue 9, layered after).
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import inspect
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from common import block, machine, median_time

import jaxpallet as jp
from jaxpallet.reference import numpy_model as RN

try:
    from jaxpallet.search import objective as ev_objective
except ImportError:  # a checkout from before the problem's split (the --baseline)
    from jaxpallet.search import problem as ev_objective
from jaxpallet.search import problem as ev_problem
from jaxpallet.search.layout import make_layout
from jaxpallet.search.programs import compiler_options


def compiled(fn, *args):
    """``fn`` jitted and compiled for ``args`` with the package's XLA options."""
    return jax.jit(fn).lower(*args).compile(compiler_options=compiler_options() or None)


COLUMNS = ("population", "M", "samples", "median_s", "samples_per_s", "per_gflops", "flops", "transcendentals", "bytes", "vs_numpy")


def matmul_gflops(repeats: int = 5, n: int = 2048) -> float:
    a = np.random.default_rng(0).normal(size=(n, n))
    b = np.random.default_rng(1).normal(size=(n, n))
    med, _ = median_time(lambda: a @ b, repeats)
    return 2.0 * n**3 / med / 1e9


LAYOUT_ARGUMENT = "layout" in inspect.signature(ev_objective.population_fitness).parameters
"""Whether this checkout passes the layout to the evaluator (else it is a field of the problem)."""


def fitness_program(problem, layout):
    """(the problem as the population's fitness takes it, the compiled fitness of it)."""
    if not LAYOUT_ARGUMENT:  # an older checkout: the layout inside the problem
        if layout is not None:
            problem = dataclasses.replace(problem, layout=layout)
        problem = getattr(ev_objective, "for_population", lambda p: p)(problem)
        return problem, lambda pop: compiled(ev_objective.population_fitness, problem, pop)
    problem = ev_objective.for_population(problem, layout)
    return problem, lambda pop: compiled(functools.partial(ev_objective.population_fitness, layout=layout), problem, pop)


def cost_per_sample(problem, pop, precision: str) -> dict[str, float]:
    """XLA's cost analysis per trajectory-sample (``jaxpallet.search.cost`` where the
    checkout has it, else the same computation here)."""
    try:
        from jaxpallet.search.cost import evaluator_cost
    except ImportError:  # an older checkout (--baseline)
        whole = dataclasses.replace(problem, layout=make_layout(1, chunk_size=None))
        cost = compiled(ev_objective.population_fitness, whole, pop).cost_analysis()
        cost = cost[0] if isinstance(cost, list) else cost
        n = pop.shape[0] * problem.grid.size
        return {
            k: float(cost.get(key, float("nan"))) / n
            for k, key in (("flops", "flops"), ("transcendentals", "transcendentals"), ("bytes", "bytes accessed"))
        }
    return evaluator_cost(problem, pop, precision) if LAYOUT_ARGUMENT else evaluator_cost(problem, pop)


def print_table(label: str, gflops: float, rows: list[dict]) -> None:
    print(f"\n{label}: NumPy float64 matmul (2048^2) {gflops:.1f} GFLOP/s")
    print(
        "| population | M | precision | samples N | median ms | samples/s | samples/s per GFLOP/s"
        " | flops/sample | transc./sample | bytes/sample | vs NumPy model | rel. diff. from NumPy |"
    )
    print("|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(
            f"| {r['population']} | {r['M']} | {r.get('precision', 'float64')} | {r['samples']} | {r['median_s'] * 1e3:.2f} | "
            f"{r['samples_per_s']:.3g} | "
            f"{r['per_gflops']:.3g} | {r['flops']:.0f} | {r['transcendentals']:.1f} | {r['bytes']:.0f} | {r['vs_numpy']:.1f}x | "
            f"{r['max_rel_vs_numpy']:.1e} |",
            flush=True,
        )


def measure(args) -> dict:
    robot, task = jp.load_robot(), jp.load_task("paper")
    gflops = matmul_gflops()
    rows = []
    try:  # the precisions this checkout evaluates populations in (float64 only before issue 29)
        from jaxpallet.search.layout import PRECISIONS

        layouts = {p: make_layout(precision=p) for p in PRECISIONS}
    except ImportError:
        layouts = {"float64": None}
    for M, (precision, layout) in ((M, x) for M in args.orders for x in layouts.items()):
        full = ev_problem.make_problem(robot, task, M)
        problem, program = fitness_program(full, layout)  # in its precision, as a search takes it
        n = problem.grid.size
        fitness_np = RN.FourierFitness(robot, full.family, full.q0, full.qf, n)
        for P in args.populations:
            pop = np.random.default_rng(0).normal(scale=0.02, size=(P, problem.dim))
            pop_j = jnp.asarray(pop)
            executable = program(pop_j)
            value = np.asarray(block(executable(problem, pop_j))[0])
            med, _ = median_time(lambda: block(executable(problem, pop_j)), args.repeats)
            k = min(P, args.numpy_trajectories)
            t_np, _ = median_time(lambda: [fitness_np(z) for z in pop[:k]], 3, warmup=1)
            reference = np.asarray([fitness_np(z) for z in pop[:2]])
            t_np *= P / k
            cost = cost_per_sample(full if LAYOUT_ARGUMENT else problem, pop_j, precision)
            rate = P * n / med
            rows.append({"population": P, "M": M, "precision": precision, "samples": n, "median_s": med, "samples_per_s": rate,
                         "per_gflops": rate / gflops,
                         **cost, "vs_numpy": t_np / med,
                         "max_rel_vs_numpy": float(np.max(np.abs(value[:2] / reference - 1.0)))})  # fmt: skip
    return {"machine": machine(), "matmul_gflops": gflops, "jax": jax.__version__, "package": jp.__file__, "rows": rows}


def run_elsewhere(args, env: dict[str, str]) -> dict:
    """This benchmark in a subprocess with ``env`` added (an earlier checkout, other options)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out.json"
        cmd = [sys.executable, __file__, "--json", str(out), "--repeats", str(args.repeats),
               "--numpy-trajectories", str(args.numpy_trajectories),
               "--populations", *map(str, args.populations), "--orders", *map(str, args.orders)]  # fmt: skip
        subprocess.run(cmd, env={**os.environ, **env}, check=True, stdout=subprocess.DEVNULL)
        return json.loads(out.read_text())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=21)
    ap.add_argument("--populations", type=int, nargs="*", default=[50, 1000])
    ap.add_argument("--orders", type=int, nargs="*", default=[8, 600])
    ap.add_argument("--numpy-trajectories", type=int, default=5, help="NumPy model calls timed per case (scaled to the population)")
    ap.add_argument("--baseline", type=Path, default=None, help="a checkout of an earlier commit, measured in the same run")
    ap.add_argument("--xla-defaults", action="store_true", help="also measure this code with JAX's default XLA options")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    print(f"machine: {machine()}")
    others = {}
    if args.baseline:
        others["baseline"] = run_elsewhere(args, {"PYTHONPATH": str(args.baseline.resolve())})
    if args.xla_defaults:
        others["xla_defaults"] = run_elsewhere(args, {"JAXPALLET_XLA_OPTIONS": "off"})
    this = measure(args)
    print_table(f"this code ({Path(this['package']).parent.parent})", this["matmul_gflops"], this["rows"])
    for precision in sorted({r["precision"] for r in this["rows"]}):
        worst = max(r["max_rel_vs_numpy"] for r in this["rows"] if r["precision"] == precision)
        print(f"largest relative difference from the NumPy model in {precision} (2 individuals per case): {worst:.1e}")
    for label, other in others.items():
        print_table(f"{label} ({Path(other['package']).parent.parent})", other["matmul_gflops"], other["rows"])
    if others:
        # each of this code's rows against the other's row of the same case in the same precision, else in float64
        key = lambda r, p: (r["population"], r["M"], p)
        index = {label: {key(o, o.get("precision", "float64")): o for o in other["rows"]} for label, other in others.items()}
        match = lambda label, r: index[label].get(key(r, r["precision"])) or index[label][key(r, "float64")]
        print("\nthis code's samples/s over the others' (same run; an other without float32: its float64), and bytes/sample:")
        heads = [f"vs {k}" for k in others] + ["bytes/sample"] + [f"bytes {k}" for k in others]
        print("| population | M | precision | " + " | ".join(heads) + " |")
        print("|---:|---:|---|" + "---:|" * (2 * len(others) + 1))
        for r in this["rows"]:
            ratios = " | ".join(f"{r['samples_per_s'] / match(k, r)['samples_per_s']:.2f}x" for k in others)
            nbytes = " | ".join(f"{match(k, r)['bytes']:.0f}" for k in others)
            print(f"| {r['population']} | {r['M']} | {r['precision']} | {ratios} | {r['bytes']:.0f} | {nbytes} |")
    if args.json:
        args.json.write_text(json.dumps({**this, "others": others}, indent=1))


if __name__ == "__main__":
    t0 = time.perf_counter()
    main()
    print(f"({time.perf_counter() - t0:.0f} s)")
