"""A task: move the tool from pose S0 to pose Sf in T seconds, rest to rest (§2.4.1).

Poses are (X, Y, Z, Φ) in metres and radians in the base frame; the paper's task is
``configs/task/paper.yaml``. The joint-space boundary values come from inverse
kinematics (Tables 9/10).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import jax
import numpy as np

from jaxpallet._pytree import pytree_dataclass
from jaxpallet.errors import UnreachablePoseError
from jaxpallet.io.configs import CONFIG_DIR, group_file, read_yaml
from jaxpallet.model.geometry import Cell, check_ranges, clearances
from jaxpallet.model.kinematics import forward_kinematics, inverse_kinematics
from jaxpallet.model.robot import Robot
from jaxpallet.spec import Array, Text, field, from_config

RATED_PAYLOAD = 120.0
"""The MD1200-YJ's rated payload, kg (§2.1)."""

POSE = Array(shape=(4,), what="a pose (X, Y, Z, Φ) of 4 numbers")

Boundary = tuple[jax.Array, jax.Array]
"""A task's joint angles (4,) at S0 and Sf (:func:`joint_boundary`): computed once per
task and carried to everything that needs them."""


@pytree_dataclass
class Task:
    """A rest-to-rest point-to-point task.

    Attributes:
      start, end: (4,) poses S0 and Sf, (X, Y, Z, Φ) in m, m, m, rad.
      duration: T = tf − t0, s.
      payload: mass carried at the tool point, kg (0: the paper's no-load runs).
    """

    SETTING = "task setting"

    start: jax.Array = field(rule=POSE)
    end: jax.Array = field(rule=POSE)
    duration: jax.Array = field(rule=Array(shape=(), sign="positive", what="one number"), unit="s")
    payload: jax.Array = field(
        0.0, rule=Array(shape=(), sign="nonnegative", max=RATED_PAYLOAD, what="one number", note="(the rated payload)"), unit="kg"
    )
    name: str = field("task", rule=Text(), static=True)


def task_from_config(cfg: Mapping) -> Task:
    """Build and check a :class:`Task` from ``{name, start, end, duration, payload}``.

    Raises:
      ConfigError: naming the bad key (T <= 0, NaN, a pose without 4 numbers, a payload
        below 0 or above the rated 120 kg).
    """
    return from_config(Task, cfg, "task")


def load_task(name: str = "paper", config_dir: Path = CONFIG_DIR) -> Task:
    """Load ``configs/task/<name>.yaml``."""
    return task_from_config(read_yaml(group_file("task", name, config_dir), "task"))


def joint_boundary(robot: Robot, task: Task) -> Boundary:
    """Joint angles (4,) at the start and end of the task, by inverse kinematics, each
    within the robot's joint ranges.

    Raises:
      UnreachablePoseError: S0 or Sf is out of reach, or needs a joint outside its range
        (one line naming the pose).
    """
    q0, qf = inverse_kinematics(robot, task.start), inverse_kinematics(robot, task.end)
    if not isinstance(q0, jax.core.Tracer):
        check_ranges(robot.ranges, np.asarray(q0), np.asarray(task.start), "the start")
        check_ranges(robot.ranges, np.asarray(qf), np.asarray(task.end), "the end")
    return q0, qf


def check_ends_clear(robot: Robot, task: Task, cell: Cell, boundary: Boundary | None = None) -> None:
    """Raise a one-line :class:`~jaxpallet.errors.UnreachablePoseError` naming the pose and
    the obstacle when the box the tool carries is inside an obstacle (or below the floor)
    at the task's start or end."""
    q0, qf = joint_boundary(robot, task) if boundary is None else boundary
    arrays, names = cell.arrays(), cell.names()
    for q, pose, what in ((q0, task.start, "the start"), (qf, task.end, "the end")):
        d = np.asarray(_end_clearances(robot, arrays, q))
        i = int(np.argmin(d))
        if d[i] < -1e-9:
            shown = ", ".join(f"{v:.4g}" for v in np.asarray(pose, dtype=float))
            raise UnreachablePoseError(f"{what} pose (X, Y, Z, Φ) = ({shown}) puts the carried box {-d[i]:.3f} m inside the {names[i]}")


@jax.jit
def _end_clearances(robot: Robot, cell, q: jax.Array) -> jax.Array:
    tool = forward_kinematics(robot, q)
    return clearances(cell, (tool[0], tool[1], tool[2]), tool[3], exact=True)
