"""The time-energy trade-off of one move: the least energy at each duration, from the
shortest duration at which the robot's limits can still be met to a multiple of it.

The shortest duration T_min is found by bisection on T. The bracket's lower end is a
bound no motion can beat: joint j must cover |Δθ_j| at a mean speed of |Δθ_j| / T, so
T >= max_j |Δθ_j| n_j / ω_max,j (ω_max the motor's maximum speed, n_j the gear ratio); its
upper end is the task's own duration (stretched by 1.5 until the constrained search finds a
motion within the limits). At each trial T the constrained search runs (warm-started from
the nearest duration found feasible: a decision vector describes the same shape in
normalised time t / T, so it is a valid start at any T), and T is feasible when its answer
passes the dense check. The bisection stops when the bracket is narrower than
``tolerance`` × T_min. Then ``steps`` durations from T_min to ``span`` × T_min are
optimised in turn, each warm-started from the last, beside the 3-4-5 and 4-5-6-7 laws.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import jax.numpy as jnp
import numpy as np

from jaxpallet.errors import ConfigError
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task, joint_boundary
from jaxpallet.plan.execute import execute
from jaxpallet.plan.runs import RunPlan
from jaxpallet.records import RunRecord
from jaxpallet.spec import Real, Whole, field


@dataclasses.dataclass(frozen=True)
class TimeEnergySpec:
    """The ``time_energy:`` block.

    Attributes:
      steps: durations from T_min to span × T_min (both included).
      span: the longest duration as a multiple of T_min.
      tolerance: the bisection's relative precision on T_min.
    """

    SETTING = "time_energy setting"

    steps: int = field(12, rule=Whole(min=2, max=200))
    span: float = field(2.5, rule=Real(above=1.0, max=20.0))
    tolerance: float = field(0.01, rule=Real(above=0.0, max=0.5))


@dataclasses.dataclass(frozen=True)
class Trial:
    """One duration the bisection tried: T (s), whether the constrained search's answer is
    within the limits there, and its energy (J)."""

    T: float
    feasible: bool
    energy_J: float


@dataclasses.dataclass(frozen=True)
class DurationPoint:
    """One duration of the trade-off: the optimum's record, and the 3-4-5 and 4-5-6-7 laws'."""

    T: float
    optimum: RunRecord
    poly345: RunRecord
    poly4567: RunRecord


@dataclasses.dataclass(frozen=True)
class TimeEnergy:
    """The trade-off: the shortest duration within the limits, the bound no motion can beat
    (s), the bisection's trials and one point per duration from T_min to span x T_min."""

    T_min_s: float
    speed_bound_s: float
    trials: list[Trial]
    points: list[DurationPoint]


def speed_bound(robot: Robot, task: Task) -> float:
    """The shortest duration the motors' maximum speed allows at all, s."""
    q0, qf = joint_boundary(robot, task)
    n = np.asarray(robot.drive.gear_ratio)
    w = np.asarray(robot.limits.motor_max_speed)
    return float(np.max(np.abs(np.asarray(qf - q0)[:3]) * n / w))


def _at(task: Task, T: float) -> Task:
    return task.replace(duration=jnp.asarray(float(T)))


def shortest_duration(
    plan: RunPlan, robot: Robot, task: Task, spec: TimeEnergySpec, progress: Callable[[str], None] = lambda line: None
) -> tuple[float, np.ndarray, list[Trial]]:
    """T_min (s), the decision vector found there, and the bisection's trials."""
    trials: list[Trial] = []

    def attempt(T: float, start):
        record, z = execute(plan, robot, _at(task, T), start=start, label=f"T={T:.4g}")
        trials.append(Trial(T=T, feasible=record.feasible, energy_J=record.total))
        progress(f"[time_energy] T = {T:.4f} s: {'within the limits' if record.feasible else 'breaks ' + record.limits.worst.limit}")
        return record.feasible, z

    hi = float(task.duration)
    ok, z_hi = attempt(hi, None)
    for _ in range(6):
        if ok:
            break
        hi *= 1.5
        ok, z_hi = attempt(hi, None)
    if not ok:
        raise ConfigError(f"time_energy: no duration up to {hi:.4g} s meets the robot's limits on task {task.name!r}")
    lo = speed_bound(robot, task)
    while hi - lo > spec.tolerance * lo:
        mid = 0.5 * (lo + hi)
        ok, z = attempt(mid, z_hi)
        if ok:
            hi, z_hi = mid, z
        else:
            lo = mid
    return hi, z_hi, trials


def time_energy(
    plan: RunPlan, robot: Robot, task: Task, spec: TimeEnergySpec, progress: Callable[[str], None] = lambda line: None
) -> TimeEnergy:
    """The trade-off (see the module docstring)."""
    T_min, z, trials = shortest_duration(plan, robot, task, spec, progress)
    points = []
    for T in np.linspace(T_min, spec.span * T_min, spec.steps):
        moved = _at(task, float(T))
        record, z = execute(plan, robot, moved, start=z, label=f"T={T:.4g}")
        laws = [
            execute(dataclasses.replace(plan, name=law, law=law, M=None, search=None, seed=None), robot, moved)[0]
            for law in ("poly345", "poly4567")
        ]
        points.append(DurationPoint(float(T), record, *laws))
        progress(
            f"[time_energy] T = {T:.4f} s: optimum {record.total:.2f} J, 3-4-5 {laws[0].total:.2f} J"
            f"{'' if laws[0].feasible else ' (outside the limits)'}, 4-5-6-7 {laws[1].total:.2f} J"
        )
    return TimeEnergy(T_min_s=T_min, speed_bound_s=speed_bound(robot, task), trials=trials, points=points)


__all__ = ["DurationPoint", "TimeEnergy", "TimeEnergySpec", "Trial", "shortest_duration", "speed_bound", "time_energy"]
