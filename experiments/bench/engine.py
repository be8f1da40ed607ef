"""The refinement engine's cost per evaluation: one problem, three ways, in one run.

    .venv/bin/python experiments/bench/engine.py [--M 20] [--iterations 300] [--width 0.05] [--repeats 5]
        [--old <checkout>] [--json out.json]

The same minimisation (the paper's task at order M, limits off, one stage of L-BFGS with
memory 200 on the model smoothed at ``--width``, from the 3-4-5 path, the merit E / E0 plus
the joints' range penalty, tolerance 0 so that every step runs) by

- **engine**: ``jaxpallet.run_refine`` (search/refine.py: one compiled program, the model
  evaluated in one place, optax's L-BFGS and zoom line search driven one evaluation at a
  time);
- **optax**: a plain ``optax.lbfgs`` loop (``value_and_grad_from_state``, its own zoom line
  search), the same merit, jitted as one ``fori_loop``;
- **old engine** (``--old``, a checkout of an earlier commit, e.g. 6864dea, the one before
  the one-program engine; run in a subprocess with ``PYTHONPATH``): its ``run_refine``.

Per way: evaluations (value-and-gradient, line-search trials included), the median
seconds of ``--repeats`` warm runs, and seconds per evaluation; then each way's cost per
evaluation over the plain loop's. Compiling is not counted (each way is run once first).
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

import jax
import jax.numpy as jnp
import numpy as np
import optax

import jaxpallet as jp


def setup(M: int):
    robot, task = jp.load_robot(), jp.load_task("paper")
    problem = jp.make_problem(robot, task, M, limits=jp.limits_spec("none"))
    return problem, jnp.asarray(jp.polynomial_start(robot, task, problem))


def engine_way(args):
    """``run_refine`` of this checkout (or of ``PYTHONPATH``'s): (run, evaluations, energy)."""
    problem, z0 = setup(args.M)
    spec = jp.RefineSpec(sign_widths=(args.width,), abs_widths=(args.width,), iterations=args.iterations, memory=args.memory, tolerance=0.0)
    result, _ = jp.run_refine(spec, problem, z0)  # compile

    def run():
        jax.block_until_ready(jp.run_refine(spec, problem, z0)[0].best)

    return run, int(result.evaluations), float(result.best_energy)


def optax_way(args):
    """A plain ``optax.lbfgs`` loop over the same merit: (run, evaluations, energy)."""
    from jaxpallet.search.problem import Smoothing

    try:
        from jaxpallet.search.objective import penalised_objective, total_energy
    except ImportError:  # a checkout from before the problem's split (a baseline)
        from jaxpallet.search.problem import penalised_objective, total_energy

    problem, z0 = setup(args.M)
    smoothing = Smoothing(sign_width=jnp.asarray(args.width), abs_width=jnp.asarray(args.width))
    scale = total_energy(problem, z0)

    def merit(z):
        e, penalty = penalised_objective(problem, z, smoothing)
        return e / scale + penalty

    solver = optax.lbfgs(memory_size=args.memory)
    value_and_grad = optax.value_and_grad_from_state(merit)

    @jax.jit
    def loop(z):
        def step(_, carry):
            z, state, evals = carry
            value, grad = value_and_grad(z, state=state)
            updates, state = solver.update(grad, state, z, value=value, grad=grad, value_fn=merit)
            trials = optax.tree_utils.tree_get(state, "num_linesearch_steps")
            return optax.apply_updates(z, updates), state, evals + trials

        z, _, evals = jax.lax.fori_loop(0, args.iterations, step, (z, solver.init(z), jnp.asarray(0)))
        return z, evals

    z, evals = jax.block_until_ready(loop(z0))
    # value_and_grad_from_state reuses the line search's last value and gradient: the
    # evaluations are the line-search trials (plus the first step's own)
    return (lambda: jax.block_until_ready(loop(z0))), int(evals) + 1, float(total_energy(problem, z))


def measure(ways: dict, repeats: int) -> dict:
    """Each way's median seconds over ``repeats`` runs, the ways interleaved (a noisy
    machine slows them alike)."""
    times = {k: [] for k in ways}
    for _ in range(repeats):
        for k, (run, _, _) in ways.items():
            t0 = time.perf_counter()
            run()
            times[k].append(time.perf_counter() - t0)
    return {k: {"evaluations": ways[k][1], "seconds": float(np.median(times[k])), "energy": ways[k][2]} for k in ways}


def elsewhere(args, checkout: Path) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out.json"
        cmd = [sys.executable, __file__, "--only-engine", "--json", str(out), "--M", str(args.M), "--iterations", str(args.iterations),
               "--width", str(args.width), "--repeats", str(args.repeats), "--memory", str(args.memory)]  # fmt: skip
        subprocess.run(cmd, env={**os.environ, "PYTHONPATH": str(checkout.resolve())}, check=True, stdout=subprocess.DEVNULL)
        return json.loads(out.read_text())["engine"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--M", type=int, default=20)
    ap.add_argument("--iterations", type=int, default=300)
    ap.add_argument("--width", type=float, default=0.05)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--memory", type=int, default=200, help="L-BFGS memory")
    ap.add_argument("--old", type=Path, default=None, help="a checkout of an earlier commit (its engine, in a subprocess)")
    ap.add_argument("--only-engine", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    if args.only_engine:
        args.json.write_text(json.dumps({"engine": measure({"engine": engine_way(args)}, args.repeats)["engine"]}))
        return
    ways = {} if args.old is None else {"old engine": elsewhere(args, args.old)}
    ways.update(measure({"engine": engine_way(args), "optax": optax_way(args)}, args.repeats))
    per = {k: w["seconds"] / max(w["evaluations"], 1) for k, w in ways.items()}
    print(f"paper task, M = {args.M}, limits off, one stage at width {args.width}, {args.iterations} L-BFGS steps "
          f"(memory {args.memory}), median of {args.repeats} warm runs (engine and optax interleaved); "
          f"JAX {jax.__version__}, optax {optax.__version__}")  # fmt: skip
    print("| way | evaluations | seconds | ms per step | ms per evaluation | per evaluation / optax's | energy J |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for k, w in ways.items():
        step = 1e3 * w["seconds"] / args.iterations
        cells = (
            w["evaluations"],
            f"{w['seconds']:.3f}",
            f"{step:.3f}",
            f"{1e3 * per[k]:.3f}",
            f"{per[k] / per['optax']:.2f}x",
            f"{w['energy']:.3f}",
        )
        print(f"| {k} | " + " | ".join(map(str, cells)) + " |")
    print("(the old engine counted one evaluation a step more than ran: optax reuses the line search's last; compare it by ms per step)")
    if args.json:
        doc = {"M": args.M, "iterations": args.iterations, "width": args.width, "memory": args.memory, "ways": ways}
        args.json.write_text(json.dumps(doc, indent=1))


if __name__ == "__main__":
    main()
