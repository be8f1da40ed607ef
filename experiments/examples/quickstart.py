"""Quick start: plan a minimum-energy motion in Python, check it, save it, export it.

    .venv/bin/python experiments/examples/quickstart.py [output folder]

Plans the paper's move (S0 -> Sf in 3.5 s) with the Fourier law of order 8 under the
robot's speed and torque limits with the best preset (the default), compares it with the
3-4-5 law and with the best-known energy of the same problem, and writes an optimize
output folder (readable with jaxpallet.load_result) and a 1 ms CSV for a controller.
"""

import sys
from pathlib import Path

import numpy as np

import jaxpallet as jp

out = Path(sys.argv[1] if len(sys.argv) > 1 else "outputs/quickstart")

robot = jp.load_robot()  # the calibrated MD1200-YJ (configs/robot/md1200yj.yaml)
task = jp.load_task("paper")  # S0 -> Sf in 3.5 s, rest to rest, no payload

baseline = jp.optimize(robot, task, law="poly345")
result = jp.optimize(robot, task, M=8)  # search="best"; limits=None: the robot's speed and torque limits
print(f"3-4-5 law:       {baseline.total:8.2f} J (shared DC bus {float(baseline.drive.shared_bus):.2f} J)")
print(f"Fourier, M = 8:  {result.total:8.2f} J (shared DC bus {float(result.drive.shared_bus):.2f} J), feasible: {result.feasible}")
print(f"saving: {100 * (1 - result.total / baseline.total):.1f}%; peak jerk / 3-4-5: {np.round(result.limits.jerk_vs_345, 1)}")
print(f"the search: {result.record.search_info.strategy}, {result.record.search_info.evaluations} evaluations")
if result.record.gap is not None:  # the best-known table holds this problem
    print(f"gap to the best known ({result.record.gap.best_known_J:.2f} J): {result.record.gap.gap_pct:+.3f}%")

m = result.motion(np.linspace(0.0, float(task.duration), 5))  # q, qd, qdd, jerk at any times, (5, 4)
print("joint angles (rad) at t = 0, T/4, T/2, 3T/4, T:\n", np.round(np.asarray(m.q), 4))
c = result.coefficients  # a0, a_n, b_n per joint (rad)
print("waist: a0 =", round(float(c.a0[0]), 4), "a1..a3 =", np.round(c.a[0, :3], 4), "b1..b3 =", np.round(c.b[0, :3], 4))

result.save(out)  # an optimize output folder: results.json, runs/<name>.json and .npz
again = jp.load_result(out)
assert again.total == result.total
csv = result.export(out / "M0_8_best_1ms.csv", dt=0.001)  # t_s, q1..q4, ..., P_bus at 1 ms
print(f"wrote {out} and {csv}")
