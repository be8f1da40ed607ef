"""jaxpallet against what a user would pick instead: one Markdown table (``make bench``).

    .venv/bin/python experiments/bench/run_all.py [--out experiments/bench/results.md] [--quick]

Every time is the median of repeated runs after a warm-up; energies of stochastic searches
are the median over seeds. The machine is named in the table's header.

1. Evaluator throughput (trajectory-samples per second) at populations 50 and 1000, orders
   8 and 600: the jit + vmap evaluator, the same JAX code jitted but called one individual
   at a time (each call returning a float, as a fitness function does), and the independent
   NumPy implementation one individual at a time (the way MATLAB's ga calls a fitness
   function). One-at-a-time times are measured on a sample of individuals and scaled.
2. Compile time against run time: one ga_paper run, and a sweep (``--sweep-records`` may
   name a finished sweep's sweep.jsonl to summarise instead of running a short one).
3. Peer optimisers on the same objective, each given 10 000 energy evaluations at M = 8
   and M = 50: pycma's CMA-ES, SciPy's differential_evolution and pymoo's GA, beside
   jaxpallet's ga_paper, CMA-ES, hybrid (CMA-ES then L-BFGS) and gradient (L-BFGS) at
   the same budget or less (an L-BFGS evaluation is one energy and its gradient). The
   peers get jaxpallet's jitted batched energy through their own vectorised interfaces,
   so the comparison is of the optimisers and their loops, not of the energy code.
4. Peak memory of the evaluator at population 1000, M = 600, all at once and in the
   default (auto) chunks.
5. Quality: the best preset beside IPOPT (experiments/bench/ipopt_peer.py) at M = 8, 20, 50
   and 600, limits off and on, energy, gap to the best known and run time
   (experiments/bench/quality.py; ``--quality-results`` tabulates a finished run's file).
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as dt
import json
import math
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
from jaxpallet._compiles import compile_log
from jaxpallet.cli import compose_config
from jaxpallet.io.configs import load_preset
from jaxpallet.io.stores import SweepStore
from jaxpallet.reference import numpy_model as RN
from jaxpallet.report.sweep import summarise
from jaxpallet.search import objective as ev_objective
from jaxpallet.search import problem as ev_problem
from jaxpallet.search import starts as ev_starts
from jaxpallet.search.evolution import SearchSpec, run_search
from jaxpallet.search.layout import make_layout
from jaxpallet.search.method import run_method
from jaxpallet.search.refine import RefineSpec
from jaxpallet.spec import from_config

ROWS: list[tuple[str, str, str, str]] = []
BUDGET = 10_000


def row(section: str, case: str, value: str, note: str = "") -> None:
    ROWS.append((section, case, value, note))
    print(f"| {section} | {case} | {value} | {note} |", flush=True)


# ----------------------------------------------------------------------------- 1. throughput


def throughput(robot, task, repeats: int, quick: bool) -> None:
    jit_total = jax.jit(ev_objective.total_energy)
    for M in (8, 600):
        problem = ev_problem.make_problem(robot, task, M)
        N = problem.grid.size
        fitness_np = RN.FourierFitness(robot, problem.family, problem.q0, problem.qf, N)
        for P in (50, 1000):
            pop = np.random.default_rng(0).normal(scale=0.02, size=(P, problem.dim))
            pop_j = jnp.asarray(pop)
            whole = make_layout(1, chunk_size=None)
            t_whole, _ = median_time(lambda: block(ev_objective.population_fitness(problem, pop_j, whole)), repeats)
            t_batched, _ = median_time(lambda: block(ev_objective.population_fitness(problem, pop_j)), repeats)  # auto chunks
            k = min(P, 10 if M == 600 else 25)
            sample = [jnp.asarray(z) for z in pop[:k]]
            t_jit, _ = median_time(lambda: [float(jit_total(problem, z)) for z in sample], max(3, repeats // 2))
            t_jit *= P / k
            k_np = min(P, 3 if M == 600 or quick else 10)
            t_np, _ = median_time(lambda: [fitness_np(z) for z in pop[:k_np]], 3, warmup=1)
            t_np *= P / k_np
            chunk = jp.PopulationLayout().chunk_for(P, N)
            case = f"population {P}, M = {M} ({N} samples)"
            rate = lambda t: f"{P * N / t:.3g}"
            label = f"chunks of {chunk}" if chunk else "all at once"
            row("evaluator", f"{case}: jit + vmap, {label} (default)", f"{t_batched * 1e3:.1f} ms", f"{rate(t_batched)} samples/s")
            if chunk:
                row("evaluator", f"{case}: jit + vmap, all at once", f"{t_whole * 1e3:.1f} ms", f"{rate(t_whole)} samples/s")
            row(
                "evaluator",
                f"{case}: JAX jit, one at a time",
                f"{t_jit * 1e3:.1f} ms",
                f"{rate(t_jit)} samples/s; batched {t_jit / t_batched:.1f}x faster",
            )
            row(
                "evaluator",
                f"{case}: NumPy, one at a time",
                f"{t_np * 1e3:.0f} ms",
                f"{rate(t_np)} samples/s; batched {t_np / t_batched:.1f}x faster",
            )


# ----------------------------------------------------------------------------- 2. compile vs run


def compile_vs_run(robot, task, sweep_records: Path | None) -> None:
    spec = dataclasses.replace(from_config(SearchSpec, load_preset("search", "ga_paper"), "search"), progress_every=0)
    for M in (8, 600):
        problem = ev_problem.make_problem(robot, task, M)
        z0 = ev_starts.polynomial_start(robot, task, problem)
        with compile_log() as log:
            _, timing = run_search(spec, problem, z0, seed=0)
        share = log.compile_s / (log.compile_s + timing.run_s)
        row(
            "compile vs run",
            f"ga_paper, M = {M}",
            f"{log.compile_s:.1f} s + {timing.run_s:.1f} s",
            f"compiling {100 * share:.0f}% ({log.programs} programs)",
        )
    if sweep_records is not None and sweep_records.exists():
        recs = list(SweepStore(sweep_records).load(repair=False).values())
        s = summarise(recs, recs[0].energy_345)
        label = f"sweep M = {s['first']}..{s['last']} ({recs[0].run.search}, {sweep_records})"
    else:
        from jaxpallet.cli import run

        out = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
        cfg = compose_config(
            ["experiment=sweep_m", "sweep.stop=60", "sweep.evolution_restarts=1", "search.progress_every=0", f"output_dir={out}"]
        )
        s = run(cfg)
        label = "sweep M = 3..60 (experiment=sweep_m, one CMA-ES restart)"
    compute = s["wall_s"] - s["compile_s"]
    row(
        "compile vs run",
        label,
        f"{s['compile_s']:.0f} s + {compute:.0f} s",
        f"compiling {100 * s['compile_share']:.0f}% of {s['wall_s'] / 60:.1f} min",
    )


# ----------------------------------------------------------------------------- 3. peers


def jaxpallet_specs() -> dict[str, SearchSpec]:
    """jaxpallet's searches at the 10 000-evaluation budget."""
    ga = dataclasses.replace(from_config(SearchSpec, load_preset("search", "ga_paper"), "search"), progress_every=0)  # 50 x 201
    cma = dataclasses.replace(
        from_config(SearchSpec, load_preset("search", "cma"), "search"),
        max_generations=BUDGET // 50 - 1,
        stall_generations=BUDGET,
        progress_every=0,
    )
    refine = RefineSpec(sign_widths=(1.0, 0.25), abs_widths=(1.0, 0.25), iterations=600)
    hybrid = dataclasses.replace(cma, name="hybrid", max_generations=BUDGET // 100 - 1, refine=refine)  # ~5 000 + L-BFGS
    gradient = from_config(SearchSpec, load_preset("search", "gradient"), "search")  # at most 4 x 300 L-BFGS steps
    return {"jaxpallet ga_paper": ga, "jaxpallet CMA-ES": cma, "jaxpallet hybrid": hybrid, "jaxpallet gradient": gradient}


def run_pycma(problem, z0, seed):
    import cma

    es = cma.CMAEvolutionStrategy(np.asarray(z0), 0.05, {"popsize": 50, "maxfevals": BUDGET, "seed": seed + 1, "verbose": -9})
    used = 0
    while not es.stop():
        X = es.ask()
        f = np.asarray(ev_objective.population_fitness(problem, jnp.asarray(np.array(X)))[0])
        es.tell(X, f.tolist())
        used += len(X)
    return float(es.result.fbest), used


def run_scipy_de(problem, z0, seed):
    from scipy.optimize import differential_evolution

    dim = problem.dim
    popsize = max(1, math.ceil(50 / dim))
    per_gen = popsize * dim
    bounds = [(float(x) - 0.25, float(x) + 0.25) for x in np.asarray(z0)]
    used = [0]

    def f(X):  # vectorized: X is (dim, S)
        used[0] += X.shape[1]
        return np.asarray(ev_objective.population_fitness(problem, jnp.asarray(X.T))[0])

    res = differential_evolution(
        f,
        bounds,
        popsize=popsize,
        maxiter=BUDGET // per_gen - 1,
        tol=0,
        polish=False,
        vectorized=True,
        updating="deferred",
        seed=seed,
        x0=np.asarray(z0),
    )
    return float(res.fun), used[0]


def run_pymoo_ga(problem, z0, seed):
    from pymoo.algorithms.soo.nonconvex.ga import GA
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    z0 = np.asarray(z0)

    class Energy(Problem):
        def __init__(self):
            super().__init__(n_var=len(z0), n_obj=1, xl=z0 - 0.25, xu=z0 + 0.25)

        def _evaluate(self, X, out, *args, **kwargs):
            out["F"] = np.asarray(ev_objective.population_fitness(problem, jnp.asarray(X))[0])[:, None]

    rng = np.random.default_rng(seed)
    X0 = np.clip(z0 + 0.05 * rng.normal(size=(50, len(z0))), z0 - 0.25, z0 + 0.25)
    X0[0] = z0
    res = minimize(Energy(), GA(pop_size=50, sampling=X0, eliminate_duplicates=True), ("n_eval", BUDGET), seed=seed, verbose=False)
    return float(res.F[0]), int(res.algorithm.evaluator.n_eval)


def peers(robot, task, seeds: int) -> None:
    for M in (8, 50):
        problem = ev_problem.make_problem(robot, task, M)
        z0 = ev_starts.polynomial_start(robot, task, problem)
        block(ev_objective.population_fitness(problem, jnp.zeros((50, problem.dim))))
        contenders = {name: (lambda s, spec=spec: _run_jaxpallet(spec, problem, z0, s)) for name, spec in jaxpallet_specs().items()}
        contenders |= {
            "pycma CMA-ES": lambda s: run_pycma(problem, z0, s),
            "SciPy differential_evolution": lambda s: run_scipy_de(problem, z0, s),
            "pymoo GA": lambda s: run_pymoo_ga(problem, z0, s),
        }
        for name, fn in contenders.items():
            fn(0)  # warm-up: compiles what it needs
            energies, walls, evals = [], [], []
            for seed in range(seeds):
                t0 = time.perf_counter()
                e, used = fn(seed)
                walls.append(time.perf_counter() - t0)
                energies.append(e)
                evals.append(used)
            row(
                "peers (10 000 evaluations)",
                f"M = {M} ({problem.dim} dims): {name}",
                f"{np.median(energies):.2f} J",
                f"wall {np.median(walls):.2f} s; {int(np.median(evals))} evaluations; seeds {min(energies):.1f}-{max(energies):.1f} J",
            )


def _run_jaxpallet(spec, problem, z0, seed):
    found = run_method(spec, problem, z0, seed)
    return float(ev_objective.total_energy(problem, jnp.asarray(found.z))), found.info.evaluations


# ----------------------------------------------------------------------------- 4. memory

MEMORY_SCRIPT = r"""
import json, resource, sys
import jax, jax.numpy as jnp, numpy as np
import jaxpallet as jp
from jaxpallet.search import problem as ev_problem
from jaxpallet.search import objective as ev_objective
from jaxpallet.search import starts as ev_starts
from jaxpallet.search.layout import make_layout
chunk = None if sys.argv[1] == "none" else sys.argv[1]
robot, task = jp.load_robot(), jp.load_task("paper")
problem = ev_problem.make_problem(robot, task, 600)
layout = make_layout(1, chunk_size=chunk)
pop = jnp.asarray(np.random.default_rng(0).normal(scale=0.02, size=(1000, problem.dim)))
compiled = ev_objective.population_fitness.lower(problem, pop, layout).compile()
stats = compiled.memory_analysis()
f, _ = compiled(problem, pop)
f.block_until_ready()
print(json.dumps({"temp": stats.temp_size_in_bytes, "args": stats.argument_size_in_bytes,
                  "out": stats.output_size_in_bytes, "maxrss_kib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
                  "mean_energy": float(jnp.mean(f))}))
"""


def memory() -> None:
    for chunk in ("none", "auto"):
        proc = subprocess.run([sys.executable, "-c", MEMORY_SCRIPT, chunk], capture_output=True, text=True, timeout=1200)
        label = "all at once" if chunk == "none" else "chunks of 10 (auto, the default)"
        if proc.returncode != 0:
            row("memory", f"population 1000, M = 600, {label}", "failed", proc.stderr.strip().splitlines()[-1][:120])
            continue
        m = json.loads(proc.stdout.strip().splitlines()[-1])
        gib = (m["temp"] + m["args"] + m["out"]) / 2**30
        row(
            "memory",
            f"population 1000, M = 600, {label}",
            f"{gib:.2f} GiB",
            f"XLA buffers; process peak RSS {m['maxrss_kib'] / 2**20:.2f} GiB",
        )


# ----------------------------------------------------------------------------- 5. quality


QUALITY_ORDERS = (8, 20, 50, 600)


def quality(robot, task, results: Path | None) -> None:
    """The best preset beside IPOPT at M = 8, 20, 50 and 600, limits off and on, each against
    the best-known energy (experiments/bench/quality.py: ``--quality-results`` names its
    result file instead of running it)."""
    import quality as q

    if results is None or not results.exists():
        results = Path(tempfile.mkdtemp(prefix="bench-quality-")) / "quality.json"
        cmd = [
            sys.executable,
            str(Path(q.__file__)),
            "--presets",
            "best",
            "ipopt",
            "--orders",
            *map(str, QUALITY_ORDERS),
            "--out",
            str(results),
        ]
        subprocess.run(cmd, check=True)
    rows = json.loads(results.read_text())
    for r in sorted(rows, key=lambda r: (r["limits"], r["M"], r["preset"])):
        if r["task"] != task.name or r["preset"] not in ("best", "ipopt"):
            continue
        limits = jp.limits_spec(r["limits"] if r["limits"] == "none" else None)
        entry = q.best_known.read_table().get(q.best_known.problem_key(robot, task, r["M"], max(1000, 8 * r["M"]), limits))
        case = f"{r['preset']}, limits {r['limits']}, M = {r['M']}"
        if "skipped" in r:
            row("quality (vs best known)", case, "not run", r["skipped"])
            continue
        gap = "" if entry is None else f"gap {100 * (r['energy_J'] / entry.energy_J - 1):+.3f}%; "
        within = "no limits enforced" if r["limits"] == "none" else "within the limits" if r["feasible"] else "OUTSIDE the limits"
        row("quality (vs best known)", case, f"{r['energy_J']:.3f} J", f"{gap}run {r['run_s']:.1f} s; {within}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "results.md")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--sweep-records", type=Path, default=None, help="a finished sweep's sweep.jsonl to summarise")
    ap.add_argument("--quality-results", type=Path, default=None, help="a quality.py result file to tabulate instead of running it")
    ap.add_argument("--keep-other-sections", action="store_true", help="keep the rows of the sections --only leaves out")
    ap.add_argument("--quick", action="store_true", help="fewer repeats and seeds (a smoke run)")
    ap.add_argument("--only", nargs="*", default=["throughput", "compile", "peers", "memory", "quality"])
    args = ap.parse_args()
    if args.quick:
        args.repeats, args.seeds = 3, 1
    robot, task = jp.load_robot(), jp.load_task("paper")
    header = f"jaxpallet benchmarks, {dt.date.today().isoformat()}; {machine()}"
    print(header + "\n\n| section | case | median | notes |\n|---|---|---:|---|", flush=True)
    if "throughput" in args.only:
        throughput(robot, task, args.repeats, args.quick)
    if "compile" in args.only:
        compile_vs_run(robot, task, args.sweep_records)
    if "peers" in args.only:
        peers(robot, task, args.seeds)
    if "memory" in args.only:
        memory()
    if "quality" in args.only:
        quality(robot, task, args.quality_results)
    rows = ROWS
    if args.keep_other_sections and args.out.exists():  # the rows of the sections not run now, as they were
        ran = {r[0] for r in ROWS}
        old = [line.strip("|").split(" | ") for line in args.out.read_text().splitlines() if line.startswith("| ") and " | " in line]
        rows = [tuple(c.strip() for c in r) for r in old[1:] if len(r) == 4 and r[0].strip() not in ran] + ROWS
        header += " (sections not run now: from the file's earlier run)"
    table = "\n".join(["| section | case | median | notes |", "|---|---|---:|---|", *(f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows)])
    args.out.write_text(f"{header}\n\n{table}\n")
    print(f"\nwrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
