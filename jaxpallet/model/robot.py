"""The robot model's parameters as an immutable JAX pytree, and the rules they obey.

A :class:`Robot` is data only: kinematics, dynamics, friction, spring and energy are
functions of ``(robot, state)`` (the brax/MJX split of model and state). Every numeric
parameter is a float64 leaf, so ``jax.grad`` differentiates an energy with respect to,
say, the spring preload (that is how :mod:`jaxpallet.fit.calibrate` fits it). Each field
declares its rule and unit (:mod:`jaxpallet.spec`); :func:`validate_robot` checks them.
Loading from ``configs/robot/<name>.yaml`` is :mod:`jaxpallet.model.load`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet._pytree import pytree_dataclass
from jaxpallet.errors import ConfigError
from jaxpallet.model.geometry import JointRanges
from jaxpallet.records import JOINT_NAMES
from jaxpallet.spec import Array, check_value, field

POSITIVE, NONNEGATIVE, FINITE, SIGN = Array(sign="positive"), Array(sign="nonnegative"), Array(), Array(sign="unit")


@pytree_dataclass
class Geometry:
    """Link lengths and offsets (docs/reference/model.md §1), metres."""

    shoulder_radius: jax.Array = field(rule=POSITIVE, unit="m")  # a
    shoulder_height: jax.Array = field(rule=POSITIVE, unit="m")  # h
    flange_radius: jax.Array = field(rule=NONNEGATIVE, unit="m")  # e_r
    flange_drop: jax.Array = field(rule=NONNEGATIVE, unit="m")  # e_z
    big_arm_length: jax.Array = field(rule=POSITIVE, unit="m")  # L2
    forearm_length: jax.Array = field(rule=POSITIVE, unit="m")  # L3
    drive_arm_length: jax.Array = field(rule=POSITIVE, unit="m")
    driving_link_length: jax.Array = field(rule=POSITIVE, unit="m")


@pytree_dataclass
class Bodies:
    """Masses and the turret's inertia (Table 8, docs/reference/model.md §2)."""

    turret_mass: jax.Array = field(rule=POSITIVE, unit="kg")
    turret_izz: jax.Array = field(rule=POSITIVE, unit="kg m^2")
    big_arm_mass: jax.Array = field(rule=POSITIVE, unit="kg")
    forearm_mass: jax.Array = field(rule=POSITIVE, unit="kg")
    drive_arm_mass: jax.Array = field(rule=POSITIVE, unit="kg")
    driving_link_mass: jax.Array = field(rule=POSITIVE, unit="kg")
    end_effector_mass: jax.Array = field(rule=NONNEGATIVE, unit="kg")
    balancing_weight: jax.Array = field(rule=NONNEGATIVE, unit="kg")


@pytree_dataclass
class Friction:
    """Stribeck parameters per joint, shape (3,), on the motor shaft (Tables 2-4)."""

    coulomb: jax.Array = field(rule=NONNEGATIVE, unit="N m")  # Mfc, level at speed
    static: jax.Array = field(rule=NONNEGATIVE, unit="N m")  # Mfs, level at w = 0
    stribeck_velocity: jax.Array = field(rule=POSITIVE, unit="rad/s")  # ws
    viscous: jax.Array = field(rule=NONNEGATIVE, unit="N m s/rad")  # sigma


@pytree_dataclass
class Drive:
    """Reducers and motors (Table 7, §2.2.2).

    ``stages[j]`` lists joint j's reducer stage ratios from the motor side;
    ``stage_signs[j]`` has one sign per shaft (motor shaft first, output last).
    """

    gear_ratio: jax.Array = field(rule=POSITIVE, unit="1")
    stages: tuple[jax.Array, jax.Array, jax.Array] = field(rule=POSITIVE, unit="1")
    stage_signs: tuple[jax.Array, jax.Array, jax.Array] = field(rule=SIGN, unit="1")
    torque_constant: jax.Array = field(rule=POSITIVE, unit="N m/A")
    winding_resistance: jax.Array = field(rule=NONNEGATIVE, unit="ohm")


@pytree_dataclass
class Spring:
    """The shoulder's balance spring cylinder (Table 5, eq 38-48)."""

    inner_ring_stiffness: jax.Array = field(rule=POSITIVE, unit="N/m")
    inner_coils: jax.Array = field(rule=POSITIVE, unit="1")
    outer_ring_stiffness: jax.Array = field(rule=POSITIVE, unit="N/m")
    outer_coils: jax.Array = field(rule=POSITIVE, unit="1")
    base_distance: jax.Array = field(rule=POSITIVE, unit="m")  # d
    arm_distance: jax.Array = field(rule=POSITIVE, unit="m")  # l, the paper's L2 in eq 44
    preload: jax.Array = field(rule=NONNEGATIVE, unit="N")  # F0

    @property
    def stiffness(self) -> jax.Array:
        """Total stiffness K = K_I + K_O, N/m (eq 38-40)."""
        return self.inner_ring_stiffness / self.inner_coils + self.outer_ring_stiffness / self.outer_coils


PER_JOINT = Array(shape=(3,), sign="positive", what="3 numbers (waist, shoulder, elbow)")
BOUND_PER_JOINT = Array(shape=(3,), sign="positive", what="3 numbers (waist, shoulder, elbow)", allow_inf=True)


@pytree_dataclass
class Limits:
    """What the robot can do, per joint (waist, shoulder, elbow), (3,) each (docs/reference/model.md §9).

    The energy model has no limits; these are the ratings a motion must respect to run on
    the real robot (:mod:`jaxpallet.model.limits` checks and enforces them).
    """

    motor_max_speed: jax.Array = field(rule=PER_JOINT, unit="rad/s")  # motor shaft
    motor_peak_torque: jax.Array = field(rule=PER_JOINT, unit="N m")  # motor side
    motor_rated_torque: jax.Array = field(rule=PER_JOINT, unit="N m")  # motor side, RMS over a motion
    reducer_peak_torque: jax.Array = field(rule=PER_JOINT, unit="N m")  # joint side, allowable acceleration torque
    jerk: jax.Array = field(rule=BOUND_PER_JOINT, unit="rad/s^3")  # .inf: none


@pytree_dataclass
class Robot:
    """All parameters of the MD1200-YJ model. Leaves are float64 arrays; the joints'
    ranges (:class:`~jaxpallet.model.geometry.JointRanges`) are static data."""

    gravity: jax.Array = field(rule=POSITIVE, unit="m/s^2")
    geometry: Geometry = field()
    bodies: Bodies = field()
    friction: Friction = field()
    drive: Drive = field()
    spring: Spring = field()
    limits: Limits = field()
    name: str = field(static=True, default="robot")
    ranges: JointRanges = field(static=True, default=JointRanges())  # static: constants of every program, not parameters

    def replace(self, **changes: Any) -> Robot:
        """A copy with top-level fields replaced (``robot.replace(spring=...)``)."""
        return dataclasses.replace(self, **changes)

    def get(self, dotted: str) -> jax.Array:
        """A parameter by its config name, e.g. ``robot.get("spring.preload")``."""
        node: Any = self
        for part in dotted.split("."):
            node = getattr(node, part)
        return node

    def with_params(self, values: Mapping[str, Any]) -> Robot:
        """A copy with parameters replaced by config name: ``{"spring.preload": F0}``.

        Values may be tracers, so ``jax.grad`` can differentiate through them; no
        validation is done here (see :func:`validate_robot`).
        """
        robot = self
        for dotted, value in values.items():
            section, _, key = dotted.rpartition(".")
            if not section:
                robot = dataclasses.replace(robot, **{key: jnp.asarray(value)})
                continue
            node = getattr(robot, section)
            if not hasattr(node, key):
                raise ConfigError(f"robot has no parameter {dotted!r}")
            robot = dataclasses.replace(robot, **{section: dataclasses.replace(node, **{key: jnp.asarray(value)})})
        return robot


SECTIONS = {"geometry": Geometry, "bodies": Bodies, "friction": Friction, "spring": Spring, "limits": Limits}
"""The robot config's sections read field by field (``drive`` has per-joint lists)."""


def _validate_node(node: Any, path: str) -> None:
    for f in dataclasses.fields(node):
        if f.metadata.get("static"):
            continue
        value = getattr(node, f.name)
        sub = f"{path}.{f.name}"
        if dataclasses.is_dataclass(value):
            _validate_node(value, sub)
        elif isinstance(value, tuple):
            for j, item in zip(JOINT_NAMES, value, strict=True):
                check_value(f"{sub}[{j}]", item, f.metadata.get("rule") or FINITE, f.metadata.get("unit", ""))
        else:
            check_value(sub, value, f.metadata.get("rule") or FINITE, f.metadata.get("unit", ""))


def validate_robot(robot: Robot) -> Robot:
    """Check every parameter (finite, and positive or non-negative as it must be).

    Raises:
      ConfigError: naming the first bad parameter, its value and unit.
    """
    if isinstance(robot.gravity, jax.core.Tracer):
        return robot  # inside jit or grad: values were checked when the robot was built
    _validate_node(robot, "robot")
    shapes = {
        "friction": [getattr(robot.friction, f.name).shape for f in dataclasses.fields(Friction)],
        "drive": [robot.drive.gear_ratio.shape, robot.drive.torque_constant.shape],
    }
    for section, found in shapes.items():
        for shape in found:
            if shape != (3,):
                raise ConfigError(f"robot.{section}: per-joint values need 3 entries (waist, shoulder, elbow), got shape {shape}")
    for j, stages, signs in zip(JOINT_NAMES, robot.drive.stages, robot.drive.stage_signs, strict=True):
        if np.ndim(stages) != 1 or np.size(stages) < 1:
            raise ConfigError(f"robot.drive.{j}_stages = {np.asarray(stages).tolist()} needs at least one stage ratio")
        if np.shape(signs) != (np.size(stages) + 1,):
            raise ConfigError(
                f"robot.drive.{j}_stage_signs = {np.asarray(signs).tolist()} needs {np.size(stages) + 1} "
                f"entries (one per shaft) for {np.size(stages)} stage(s)"
            )
    return robot


__all__ = ["JOINT_NAMES", "SECTIONS", "Bodies", "Drive", "Friction", "Geometry", "Limits", "Robot", "Spring", "validate_robot"]
