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
from typing import Any

import jax.numpy as jnp
import numpy as np

from jaxpallet.errors import ConfigError
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task, joint_boundary
from jaxpallet.plan.execute import execute
from jaxpallet.plan.runs import RunPlan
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
) -> tuple[float, np.ndarray, list[dict[str, Any]]]:
    """T_min (s), the decision vector found there, and the trials [{T, feasible, energy}]."""
    trials: list[dict[str, Any]] = []

    def attempt(T: float, start):
        output, z = execute(plan, robot, _at(task, T), start=start, label=f"T={T:.4g}")
        rec = output.record
        trials.append({"T": T, "feasible": bool(rec["feasible"]), "energy_J": float(rec["energy"]["sum"]["total"])})
        progress(f"[time_energy] T = {T:.4f} s: {'within the limits' if rec['feasible'] else 'breaks ' + rec['limits']['worst']['limit']}")
        return bool(rec["feasible"]), z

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
) -> dict[str, Any]:
    """The trade-off (see the module docstring): rows per duration and the bisection."""
    T_min, z, trials = shortest_duration(plan, robot, task, spec, progress)
    rows = []
    for T in np.linspace(T_min, spec.span * T_min, spec.steps):
        moved = _at(task, float(T))
        output, z = execute(plan, robot, moved, start=z, label=f"T={T:.4g}")
        rec = output.record
        row = {"T_s": float(T), "energy_opt_J": float(rec["energy"]["sum"]["total"]), "feasible_opt": bool(rec["feasible"])}
        for law, key in (("poly345", "345"), ("poly4567", "4567")):
            base = dataclasses.replace(plan, name=law, law=law, M=None, search=None, seed=None)
            b = execute(base, robot, moved)[0].record
            row[f"energy_{key}_J"] = float(b["energy"]["sum"]["total"])
            row[f"feasible_{key}"] = bool(b["feasible"])
        row["bus_opt_J"] = float(rec["drive"]["shared_bus"])
        rows.append(row)
        progress(
            f"[time_energy] T = {T:.4f} s: optimum {row['energy_opt_J']:.2f} J, 3-4-5 {row['energy_345_J']:.2f} J"
            f"{'' if row['feasible_345'] else ' (outside the limits)'}, 4-5-6-7 {row['energy_4567_J']:.2f} J"
        )
    return {"T_min_s": T_min, "speed_bound_s": speed_bound(robot, task), "bisection": trials, "rows": rows}


__all__ = ["TimeEnergySpec", "shortest_duration", "speed_bound", "time_energy"]
