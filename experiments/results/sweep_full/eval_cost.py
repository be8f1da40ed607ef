"""The refinement's cost per evaluation at orders M (eval_cost.txt beside it):

    .venv/bin/python experiments/results/sweep_full/eval_cost.py 128 256 400 600

Default limits, the paper's task, one stage of L-BFGS (memory 200) from the 3-4-5 path;
each order refined twice, the second (warm) run timed; the synthesis printed is the one the
refinement computes with (jaxpallet.search.problem.for_one)."""

import sys
import time

import jax.numpy as jnp

import jaxpallet as jp
from jaxpallet.search.problem import for_one

robot, task = jp.load_robot(), jp.load_task("paper")
for M in [int(a) for a in sys.argv[1:]]:
    problem = jp.make_problem(robot, task, M, limits=jp.limits_spec("default"))
    z0 = jnp.asarray(jp.polynomial_start(robot, task, problem))
    spec = jp.RefineSpec(sign_widths=(0.05,), abs_widths=(0.05,), iterations=30, memory=200, tolerance=0.0, al_rounds=3)
    t0 = time.time()
    jp.run_refine(spec, problem, z0)
    t1 = time.time()
    r, _ = jp.run_refine(spec, problem, z0)
    t2 = time.time()
    n = int(r.evaluations)
    print(
        M,
        problem.grid.size,
        for_one(problem).synthesis,  # what the refinement computes with
        "compile+run",
        round(t1 - t0, 1),
        "run",
        round(t2 - t1, 2),
        "evals",
        n,
        "ms/eval",
        round(1000 * (t2 - t1) / n, 2),
    )
