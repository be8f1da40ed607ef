"""The ``evaluate`` job: the energy of the configured law on the configured task."""

from __future__ import annotations

from typing import Any

import numpy as np

from jaxpallet.energy_model import ENERGY_FIELDS, TimeGrid, energy
from jaxpallet.robot import JOINT_NAMES, robot_from_config
from jaxpallet.task import joint_boundary, task_from_config
from jaxpallet.trajectory import poly345


def energy_table(rows: dict[str, Any]) -> str:
    """Markdown table of per-joint energies, one row per field."""
    lines = ["| energy J | " + " | ".join(JOINT_NAMES) + " | sum |", "|---|" + "---:|" * (len(JOINT_NAMES) + 1)]
    for name in ENERGY_FIELDS:
        v = np.asarray(rows[name])
        lines.append(f"| {name} | " + " | ".join(f"{x:.3f}" for x in v) + f" | {v.sum():.3f} |")
    return "\n".join(lines)


def run(cfg: Any) -> dict[str, Any]:
    robot = robot_from_config(cfg.robot)
    task = task_from_config(cfg.task)
    q0, qf = joint_boundary(robot, task)
    grid = TimeGrid.midpoint(task.duration, int(cfg.samples))
    m = poly345(q0, qf, task.duration, grid.t)
    e = energy(robot, grid, m.q, m.qd, m.qdd, payload=task.payload).as_dict()
    print(f"3-4-5 law, task '{task.name}', {grid.size} samples")
    print(energy_table(e))
    return e
