"""Polynomial laws that clear a cell: the 3-4-5 and 4-5-6-7 paths of a move, and where one
runs through an obstacle, the same path lifted at its middle until it clears.

A move's polynomial laws stand beside its optimum in a pallet's report (the baselines of
:mod:`jaxpallet.cell.pallet`), and a law that clears is what the online planner
(:mod:`jaxpallet.cell.online`) returns where none of its refined answers clears the
stack: a collision-free motion within the limits, whatever it costs.

A detour adds ``b(s) β`` to the law (:func:`jaxpallet.motion.polynomial.detoured`, with
the bump β that lifts the tool by the detour's height at the middle of the move,
:func:`jaxpallet.plan.assess.detour_bump`): rest to rest like the law itself.
"""

from __future__ import annotations

import dataclasses

from jaxpallet.errors import UnreachablePoseError
from jaxpallet.model.geometry import Cell
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task, joint_boundary
from jaxpallet.plan.execute import execute_polynomial
from jaxpallet.plan.runs import RunPlan
from jaxpallet.records import RunRecord

DETOURS = tuple(0.05 * k for k in range(1, 41))
"""Heights (m) a polynomial law's path is lifted by at its middle, tried in turn until it
clears the cell (:func:`clear_polynomial`): 5 cm to 2 m."""


def law_plan(plan: RunPlan, cell: Cell | None, law: str, detour: float = 0.0) -> RunPlan:
    """The plan of polynomial law ``law`` (lifted by ``detour`` m at its middle) under
    ``plan``'s limits, accounting and report grid, checked against ``cell``."""
    name = law if not detour else f"{law} +{detour:.2f} m"
    return dataclasses.replace(plan, name=name, law=law, M=None, search=None, seed=None, cell=cell, detour=float(detour))


def law_record(plan: RunPlan, robot: Robot, task: Task, cell: Cell | None, law: str, detour: float = 0.0) -> RunRecord:
    """A polynomial law of a move (lifted by ``detour`` m at its middle), with the plan's
    limits and accounting, checked against ``cell``."""
    return execute_polynomial(law_plan(plan, cell, law, detour), robot, task)


def clears(record: RunRecord) -> bool:
    """Whether a motion keeps its cell's clearance (True without a cell)."""
    clearance = record.limits.limits.get("clearance")
    return clearance is None or clearance.ratio[0] <= 1.0 + record.limits.tolerance


def lowest_detour(plan: RunPlan, robot: Robot, task: Task, cell: Cell, law: str) -> tuple[float, RunRecord] | None:
    """``law``'s path lifted by the lowest of :data:`DETOURS` that clears ``cell``: the
    height (m) and the record (None: no lift does, or one is out of reach). The heights are tried doubling (5,
    10, 20, 40 cm, ...) up to the first that clears, then bisected below it: a few motions,
    not forty (an arc that clears the stack below it also clears it when lifted higher)."""
    boundary = joint_boundary(robot, task)
    tried: dict[int, RunRecord | None] = {}

    def at(i: int) -> bool | None:  # whether the lifted law clears, None when it is out of reach
        if i not in tried:
            try:
                tried[i] = execute_polynomial(law_plan(plan, cell, law, DETOURS[i]), robot, task, boundary)
            except UnreachablePoseError:
                tried[i] = None
        return None if tried[i] is None else clears(tried[i])

    low, high = -1, 0  # DETOURS[low] does not clear (-1: the law itself), DETOURS[high] is tried next
    while not at(high):
        if at(high) is None or high == len(DETOURS) - 1:  # out of reach, or the highest: no detour clears
            return None
        low, high = high, min(2 * high + 1, len(DETOURS) - 1)
    while high - low > 1:
        mid = (low + high) // 2
        if at(mid):
            high = mid
        else:
            low = mid
    return DETOURS[high], tried[high]


def clear_polynomial(plan: RunPlan, robot: Robot, task: Task, cell: Cell | None, law: str, record: RunRecord) -> RunRecord | None:
    """A polynomial law made collision-free: where the law itself (its ``record``) does not
    clear ``cell``, its path lifted at the middle by :func:`lowest_detour` (None: the law
    clears the cell, or no detour does)."""
    found = None if cell is None or clears(record) else lowest_detour(plan, robot, task, cell, law)
    return None if found is None else found[1]


def clearing_law(
    plan: RunPlan, robot: Robot, task: Task, cell: Cell, laws: tuple[str, ...] = ("poly345", "poly4567")
) -> tuple[RunPlan, RunRecord] | None:
    """The first of ``laws`` that, as it is or lifted by :func:`lowest_detour`, clears
    ``cell`` within every limit: its plan and record (None: none does)."""
    for law in laws:
        plain = law_record(plan, robot, task, cell, law)
        found = (0.0, plain) if clears(plain) else lowest_detour(plan, robot, task, cell, law)
        if found is not None and found[1].limits.feasible:
            return law_plan(plan, cell, law, found[0]), found[1]
    return None


__all__ = ["DETOURS", "clear_polynomial", "clearing_law", "clears", "law_plan", "law_record", "lowest_detour"]
