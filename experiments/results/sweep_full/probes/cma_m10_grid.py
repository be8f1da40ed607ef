"""M = 10: the best-known table's CMA-ES recipe (population 100, 1000 generations, sigma0 0.15,
then 10 stages of widths 1 -> 0.01 x 3000 L-BFGS steps; experiments/bench/best_known.py) from
the 3-4-5 path on a grid and bucket of choice; the answer's energy on 1000 and 4800 samples.

    .venv/bin/python experiments/results/sweep_full/probes/cma_m10_grid.py default 300:10:0 1000:16:0

Each argument is samples:bucket:seed. What it printed is in README.md beside it.
"""

import sys
import time
from pathlib import Path

import jax.numpy as jnp

import jaxpallet as jp
from jaxpallet.search.problem import carried

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "bench"))
from best_known import schedule

M = 10


def main() -> None:
    robot, task = jp.load_robot("md1200yj"), jp.load_task("paper")
    limits = jp.limits_spec(sys.argv[1])
    cma = jp.SearchSpec(name="cma", strategy="auto_cma", population_size=100, max_generations=1000, stall_generations=300,
                        function_tolerance=1e-7, init_std=0.15, progress_every=0, refine=schedule(1.0, 0.01, 10, 3000))  # fmt: skip
    for arg in sys.argv[2:]:
        samples, bucket, seed = (int(x) for x in arg.split(":"))
        problem = jp.make_problem(robot, task, M, samples=samples, bucket=bucket, limits=limits)
        t0 = time.perf_counter()
        found = jp.run_method(cma, problem, jp.polynomial_start(robot, task, problem), seed=seed)
        seconds = time.perf_counter() - t0
        out = []
        for report in (1000, 4800):
            q = jp.make_problem(robot, task, M, samples=report, limits=limits)
            z = carried(problem, jnp.asarray(found.z), q)
            ok = "ok" if jp.feasibility(q, z, limits).feasible else "OUT"
            out.append(f"N{report} {float(jp.total_energy(q, z)):.3f} ({ok})")
        print(f"samples {samples} bucket {bucket} seed {seed}: {'  '.join(out)}  {seconds:.0f} s", flush=True)


if __name__ == "__main__":
    main()
