"""Time the energy of one 3-4-5 trajectory after compilation; print a Markdown table.

    .venv/bin/python experiments/bench/energy.py [--repeats 50]

Medians over repeated runs (this machine is shared and noisy), compile time apart.
"""

from __future__ import annotations

import argparse
import platform
import time

import jax
import numpy as np

import jaxpallet as jp


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=50)
    args = ap.parse_args()
    robot, task = jp.load_robot(), jp.load_task("paper")
    q0, qf = jp.joint_boundary(robot, task)

    @jax.jit
    def total_energy(robot, q0, qf, grid):
        m = jp.poly345(q0, qf, task.duration, grid.t)
        return jp.energy(robot, grid, m.q, m.qd, m.qdd).total

    machine = platform.processor() or platform.machine()
    print(f"machine: {machine}, {jax.device_count()} x {jax.devices()[0].platform}, jax {jax.__version__}")
    print("| samples | compile s | median ms | min ms | samples/s | total J |")
    print("|---:|---:|---:|---:|---:|---:|")
    for n in (250, 1000, 4000):
        grid = jp.TimeGrid.midpoint(task.duration, n)
        t0 = time.perf_counter()
        e = total_energy(robot, q0, qf, grid).block_until_ready()
        compile_s = time.perf_counter() - t0
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            total_energy(robot, q0, qf, grid).block_until_ready()
            times.append(time.perf_counter() - t0)
        med = float(np.median(times))
        print(f"| {n} | {compile_s:.2f} | {med * 1e3:.3f} | {min(times) * 1e3:.3f} | {n / med:.3g} | {float(np.sum(e)):.4f} |")


if __name__ == "__main__":
    main()
