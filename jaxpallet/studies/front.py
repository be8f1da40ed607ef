"""The energy-jerk front (the paper's open problem): the optimum under a list of jerk
bounds, each a ratio to the 3-4-5 law's own peak jerk, one order M, torque and speed
limits on, each bound warm-started from the optimum of the previous (tighter) one."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np

from jaxpallet.io.stores import RunStore
from jaxpallet.model.limits import LimitsSpec
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task
from jaxpallet.motion.fourier import ORDER, samples_for_order
from jaxpallet.plan.execute import execute
from jaxpallet.plan.runs import RunPlan, plan_fingerprint, run_plan
from jaxpallet.records import RunRecord
from jaxpallet.search.evolution import SearchSpec
from jaxpallet.spec import Items, Maybe, Nested, Real, Whole, field


@dataclasses.dataclass(frozen=True)
class FrontSpec:
    """``jerk_front``: the order M, the bounds (ratios to the 3-4-5 law's peak jerk; null:
    none), the search of the bounded points (null: the job's ``search``, which the
    unbounded point uses) and the samples (null: max(1000, 8 M))."""

    SETTING = "jerk front setting"

    M: int = field(20, rule=ORDER)
    bounds: tuple[float | None, ...] = field((1.0, 1.5, 2.0, 3.0, 5.0, 10.0, None), rule=Items(Maybe(Real(above=0.0))))
    bounded: SearchSpec | None = field(None, rule=Maybe(Nested(SearchSpec)))
    samples: int | None = field(None, rule=Maybe(Whole(min=8)))


def point_name(bound: float | None) -> str:
    """``r=2`` for a bound of 2 x the 3-4-5 peak jerk, ``unbounded`` for none."""
    return "unbounded" if bound is None else f"r={bound:g}"


def front_plans(front: FrontSpec, search: SearchSpec, limits: LimitsSpec, seed: int) -> list[RunPlan]:
    """One plan per bound: the base limits with ``jerk_vs_345`` set to the bound."""
    samples = front.samples or samples_for_order(front.M)
    plans = []
    for b in front.bounds:
        point_search = search if b is None or front.bounded is None else front.bounded
        plans.append(
            run_plan(
                name=point_name(b),
                M=front.M,
                samples=samples,
                search=point_search,
                seed=seed,
                limits=dataclasses.replace(limits, jerk_vs_345=None if b is None else float(b)),
            )
        )
    return plans


def run_front(
    robot: Robot,
    task: Task,
    plans: Sequence[RunPlan],
    store: RunStore,
    say: Callable[[RunRecord], None],
) -> list[RunRecord]:
    """Optimise every point in turn (each warm-started from the last), resuming points the
    store already holds; returns the records in order."""
    records, z_prev, fp_prev = [], None, ""
    for plan in plans:
        fp = plan_fingerprint(plan, robot, task) + fp_prev  # a point depends on the one it starts from
        cached = store.load(plan.name, fp)
        if cached is not None:
            record, z = cached
        else:
            record, z = execute(plan, robot, task, label=plan.name, start=z_prev)
            store.save(plan.name, fp, record, z)
        records.append(record)
        say(record)
        z_prev, fp_prev = np.asarray(z), fp[:16]
    return records
