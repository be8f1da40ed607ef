"""Planning many tasks of the same shape in one compiled program per search stage.

Every task of a batch gets the same plan (law, order, samples, search, limits): their
problems then share shapes and static settings, so they stack into one pytree and one
program searches them all (:func:`jaxpallet.search.method.run_method_batched`). Each
answer is then checked on the dense grid, tightened if need be and recorded exactly as a
run of its own would be (:func:`jaxpallet.plan.execute.execute_fourier`), so a batched
result is the same motion as the task optimised alone.
"""

from __future__ import annotations

import time

import numpy as np

from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task
from jaxpallet.plan.execute import RunOutput, execute_fourier, start_point
from jaxpallet.plan.runs import RunPlan
from jaxpallet.search import problem as P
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
) -> list[tuple[RunOutput, np.ndarray]]:
    """Optimise every task of ``tasks`` with the Fourier ``plan``, batched.

    Args:
      batch_size: tasks side by side under ``vmap`` (see
        :func:`~jaxpallet.search.method.run_method_batched`); the batch runs in one
        program whatever its value.
      starts: per task a warm start (a decision vector of the plan's family) or None for
        the polynomial start.

    Returns:
      per task, its output (record and series) and decision vector, as
      :func:`~jaxpallet.plan.execute.execute` returns them; each record's ``time`` holds
      its share of the batch's compile and run time.
    """
    if plan.polynomial:
        raise ValueError("plan_batch plans Fourier runs; a polynomial law has nothing to search")
    t0 = time.perf_counter()
    settings = {"samples": plan.samples, "synthesis": plan.synthesis, "scale_power": plan.scale_power, "limits": plan.limits}
    problems = [P.make_problem(robot, task, plan.M, layout=layout, energy=plan.energy, **settings) for task in tasks]
    starts = starts or [None] * len(tasks)
    z0 = [
        np.asarray(start_point(robot, task, problem, plan.search)) if s is None else np.asarray(s)
        for task, problem, s in zip(tasks, problems, starts, strict=True)
    ]
    answers, infos = run_method_batched(plan.search, stack(problems), stack(z0), plan.seed, batch_size=batch_size)
    out = []
    for task, start, z, info in zip(tasks, z0, answers, infos, strict=True):
        info = {**info, "time": dict(info["time"]), "batch": len(tasks)}
        out.append(execute_fourier(plan, robot, task, start=start, searched=(z, info), layout=layout))
    share = (time.perf_counter() - t0) / len(tasks)
    for output, _ in out:
        output.record["time"]["batch_wall_s"] = share
    return out
