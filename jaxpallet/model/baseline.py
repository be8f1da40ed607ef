"""The 3-4-5 law of a task: its motion on a midpoint grid and its energy (the baseline
every result is compared with)."""

from __future__ import annotations

import dataclasses

from jaxpallet.model.energy import Energy, energy
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task, joint_boundary
from jaxpallet.motion.grid import TimeGrid
from jaxpallet.motion.polynomial import poly345
from jaxpallet.motion.sampled import Motion


@dataclasses.dataclass(frozen=True)
class Baseline:
    """The 3-4-5 motion of a task on a grid and its energy (fields (3,), J)."""

    grid: TimeGrid
    motion: Motion
    energy: Energy

    @property
    def total(self) -> float:
        """Total energy of joints 1-3 (eq 54), J."""
        return float(self.energy.total.sum())


def poly345_baseline(robot: Robot, task: Task, samples: int) -> Baseline:
    """The 3-4-5 law of ``task`` on ``TimeGrid.midpoint(T, samples)`` and its energy,
    with the task's payload."""
    q0, qf = joint_boundary(robot, task)
    grid = TimeGrid.midpoint(task.duration, samples)
    m = poly345(q0, qf, task.duration, grid.t)
    return Baseline(grid=grid, motion=m, energy=energy(robot, grid, m.q, m.qd, m.qdd, payload=task.payload))
