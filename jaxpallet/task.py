"""A task: move the tool from pose S0 to pose Sf in T seconds, rest to rest (§2.4.1).

Poses are (X, Y, Z, Φ) in metres and radians in the base frame; the paper's task is
``configs/task/paper.yaml``. The joint-space boundary values come from inverse
kinematics (Tables 9/10).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet._pytree import field, pytree_dataclass
from jaxpallet.configs import CONFIG_DIR, as_plain, group_file, read_yaml
from jaxpallet.errors import ConfigError
from jaxpallet.kinematics import inverse_kinematics
from jaxpallet.robot import Robot

RATED_PAYLOAD = 120.0
"""The MD1200-YJ's rated payload, kg (§2.1)."""


@pytree_dataclass
class Task:
    """A rest-to-rest point-to-point task.

    Attributes:
      start, end: (4,) poses S0 and Sf, (X, Y, Z, Φ) in m, m, m, rad.
      duration: T = tf − t0, s.
      payload: mass carried at the tool point, kg (0: the paper's no-load runs).
    """

    start: jax.Array = field(unit="m, m, m, rad")
    end: jax.Array = field(unit="m, m, m, rad")
    duration: jax.Array = field(rule="positive", unit="s")
    payload: jax.Array = field(rule="nonnegative", unit="kg")
    name: str = field(static=True, default="task")


def _number(cfg: Mapping, key: str, shape: tuple[int, ...]) -> jax.Array:
    if key not in cfg or cfg[key] is None:
        raise ConfigError(f"task.{key} is missing")
    try:
        arr = np.asarray(cfg[key], dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError(f"task.{key} = {cfg[key]!r} is not a number") from None
    if arr.shape != shape:
        what = "a pose (X, Y, Z, Φ) of 4 numbers" if shape == (4,) else "one number"
        raise ConfigError(f"task.{key} = {arr.tolist()} must be {what}")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"task.{key} = {arr.tolist()} is not finite")
    return jnp.asarray(arr)


def task_from_config(cfg: Mapping) -> Task:
    """Build and check a :class:`Task` from ``{name, start, end, duration, payload}``.

    Raises:
      ConfigError: naming the bad key (T <= 0, NaN, a pose without 4 numbers, a payload
        below 0 or above the rated 120 kg).
    """
    cfg = as_plain(cfg)
    task = Task(
        start=_number(cfg, "start", (4,)),
        end=_number(cfg, "end", (4,)),
        duration=_number(cfg, "duration", ()),
        payload=_number({"payload": cfg.get("payload", 0.0)}, "payload", ()),
        name=str(cfg.get("name", "task")),
    )
    if not float(task.duration) > 0.0:
        raise ConfigError(f"task.duration = {float(task.duration)} s must be > 0")
    if not 0.0 <= float(task.payload) <= RATED_PAYLOAD:
        raise ConfigError(f"task.payload = {float(task.payload)} kg must be in [0, {RATED_PAYLOAD}] (the rated payload)")
    return task


def load_task(name: str = "paper", config_dir: Path = CONFIG_DIR) -> Task:
    """Load ``configs/task/<name>.yaml``."""
    return task_from_config(read_yaml(group_file("task", name, config_dir), "task"))


def joint_boundary(robot: Robot, task: Task) -> tuple[jax.Array, jax.Array]:
    """Joint angles (4,) at the start and end of the task, by inverse kinematics.

    Raises:
      UnreachablePoseError: S0 or Sf is out of reach.
    """
    return inverse_kinematics(robot, task.start), inverse_kinematics(robot, task.end)
