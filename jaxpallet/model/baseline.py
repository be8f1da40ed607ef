"""The polynomial laws of a task (3-4-5, 4-5-6-7): motion on a midpoint grid and energy,
the baselines every result is compared with."""

from __future__ import annotations

import dataclasses

from jaxpallet.model.energy import Energy, energy
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task, joint_boundary
from jaxpallet.motion.grid import TimeGrid
from jaxpallet.motion.polynomial import polynomial
from jaxpallet.motion.sampled import Motion


@dataclasses.dataclass(frozen=True)
class Baseline:
    """A polynomial motion of a task on a grid and its energy (fields (3,), J)."""

    grid: TimeGrid
    motion: Motion
    energy: Energy

    @property
    def total(self) -> float:
        """Total energy of joints 1-3 (eq 54), J."""
        return float(self.energy.total.sum())


def polynomial_baseline(robot: Robot, task: Task, samples: int, law: str = "poly345") -> Baseline:
    """A polynomial law (``poly345`` or ``poly4567``) of ``task`` on
    ``TimeGrid.midpoint(T, samples)`` and its energy, with the task's payload."""
    q0, qf = joint_boundary(robot, task)
    grid = TimeGrid.midpoint(task.duration, samples)
    m = polynomial(law, q0, qf, task.duration, grid.t)
    return Baseline(grid=grid, motion=m, energy=energy(robot, grid, m.q, m.qd, m.qdd, payload=task.payload))
