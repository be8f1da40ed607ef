"""The refinement of this checkout (or of PYTHONPATH's) on four problems: each result's energy
(hex), evaluations, a hash of its decision vector, the line-search mismatch and the time per
evaluation (median of 3 warm runs). What it printed: engine_memory_cmp.txt beside it.

    .venv/bin/python experiments/results/engine_memory_cmp.py
    PYTHONPATH=<checkout of 8c7a630> .venv/bin/python experiments/results/engine_memory_cmp.py
"""

import hashlib
import time

import jax
import numpy as np

import jaxpallet as jp

CASES = (
    (10, 300, "default", 200, (1.0, 0.1, 0.01), 400),
    (20, 300, "none", 200, (5.0, 0.5, 0.05), 400),
    (600, 4800, "default", 200, (0.05, 0.01), 150),
    (64, 1000, "default", 20, (1.0, 0.1), 300),
)


def main() -> None:
    robot, task = jp.load_robot(), jp.load_task("paper")
    for M, N, lim, mem, widths, iters in CASES:
        prob = jp.make_problem(robot, task, M, limits=jp.limits_spec(lim), samples=N)
        z0 = np.asarray(jp.polynomial_start(robot, task, prob))
        spec = jp.RefineSpec(sign_widths=widths, abs_widths=widths, iterations=iters, memory=mem, tolerance=1e-10)
        r, _ = jp.run_refine(spec, prob, z0)
        ts = []
        for _ in range(3):
            t = time.perf_counter()
            r, _ = jp.run_refine(spec, prob, z0)
            jax.block_until_ready(r.best)
            ts.append(time.perf_counter() - t)
        t, ev = float(np.median(ts)), int(r.evaluations)
        h = hashlib.sha1(np.asarray(r.best).tobytes()).hexdigest()[:12]
        e = float(r.best_energy)
        print(f"M {M} {lim} mem {mem}: E {e.hex()} = {e:.9f} evals {ev} best-hash {h} mismatch {float(np.max(r.mismatch))}  "
              f"{t:.3f} s {t / ev * 1e3:.3f} ms/eval", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
