"""Drive-level accounting: the optimum when the search minimises the shared-bus energy.

    .venv/bin/python experiments/bench/accounting.py [--orders 8 20] [--search gradient]

On the paper's task, under the robot's default limits, each order M is optimised twice
(objective: the paper's energy, then the shared-bus energy) and every result is reported in
all three accountings beside the 3-4-5 and 4-5-6-7 laws (J).
"""

from __future__ import annotations

import argparse

from common import machine

import jaxpallet as jp


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--orders", type=int, nargs="*", default=[8, 20])
    ap.add_argument("--search", default="gradient")
    args = ap.parse_args()
    robot, task = jp.load_robot(), jp.load_task("paper")
    print(f"machine: {machine()}; task {task.name}; search {args.search}; the robot's default limits")
    print("| motion | objective | paper J | shared bus J | regenerative J (η 0.9) | brake J | peak bus W | feasible |")
    print("|---|---|---:|---:|---:|---:|---:|---|")
    rows = [("3-4-5", "-", jp.optimize(robot, task, law="poly345")), ("4-5-6-7", "-", jp.optimize(robot, task, law="poly4567"))]
    for M in args.orders:
        for objective in ("paper", "shared_bus"):
            rows.append((f"Fourier M = {M}", objective, jp.optimize(robot, task, M=M, search=args.search, energy={"objective": objective})))
    for name, objective, r in rows:
        d = r.drive
        print(
            f"| {name} | {objective} | {d['paper']:.2f} | {d['shared_bus']:.2f} | {d['regenerative']:.2f} | {d['brake']:.2f} | "
            f"{d['peak_bus']:.0f} | {'yes' if r.feasible else 'no'} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
