"""Planning many tasks of the same shape in one compiled program per search stage.

Every task of a batch gets the same plan (law, order, samples, search, limits): their
problems then share shapes and static settings, so they stack into one pytree and one
program searches them all (:func:`jaxpallet.search.method.run_method_batched`; a search
with a portfolio, such as the ``best`` preset, runs its members task by task). Each
answer is then checked on the dense grid, tightened if need be and recorded exactly as a
run of its own would be (:func:`jaxpallet.plan.execute.execute_fourier`), so a batched
result is the same motion as the task optimised alone.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from jaxpallet.model.geometry import Cell
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task
from jaxpallet.plan.execute import Start, execute_fourier, problem_of, start_point
from jaxpallet.plan.runs import RunPlan
from jaxpallet.records import RunRecord
from jaxpallet.search.layout import DEFAULT_LAYOUT, PopulationLayout
from jaxpallet.search.method import run_method_batched, stack


def plan_batch(
    plan: RunPlan,
    robot: Robot,
    tasks: list[Task],
    *,
    batch_size: int = 1,
    layout: PopulationLayout = DEFAULT_LAYOUT,
    starts: list[np.ndarray | None] | None = None,
    cells: list[Cell | None] | None = None,
) -> list[tuple[RunRecord, np.ndarray]]:
    """Optimise every task of ``tasks`` with the Fourier ``plan``, batched.

    Args:
      batch_size: tasks side by side under ``vmap`` (see
        :func:`~jaxpallet.search.method.run_method_batched`); the batch runs in one
        program whatever its value.
      starts: per task a warm start (a decision vector of the plan's family) or None for
        the polynomial start.
      cells: per task what it must clear (cells of one capacity), or None: the plan's.

    Returns:
      per task, its record and decision vector, as :func:`~jaxpallet.plan.execute.execute`
      returns them; each record's time holds its share of the batch's compile and run time
      and of its wall time (``batch_wall_s``).
    """
    if plan.polynomial:
        raise ValueError("plan_batch plans Fourier runs; a polynomial law has nothing to search")
    t0 = time.perf_counter()
    plans = [plan if cells is None else dataclasses.replace(plan, cell=c) for c in (cells or [None] * len(tasks))]
    problems = [problem_of(p, robot, task) for p, task in zip(plans, tasks, strict=True)]
    starts = starts or [None] * len(tasks)
    named = [
        start_point(robot, task, p, plan.search) if s is None else Start(np.asarray(s), "warm start")
        for task, p, s in zip(tasks, problems, starts, strict=True)
    ]
    z0 = [np.asarray(b.z) for b in named]
    searched = run_method_batched(plan.search, stack(problems), stack(z0), plan.seed, batch_size=batch_size, layout=layout)
    out = []
    for one, task, p, b, found in zip(plans, tasks, problems, named, searched, strict=True):
        boundary = (p.q0, p.qf)
        out.append(execute_fourier(one, robot, task, boundary=boundary, start=b.z, started_from=b.name, searched=found, layout=layout))
    share = (time.perf_counter() - t0) / len(tasks)
    return [(dataclasses.replace(r, time=dataclasses.replace(r.time, batch_wall_s=share)), z) for r, z in out]
