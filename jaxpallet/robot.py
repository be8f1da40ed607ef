"""The robot model's parameters as an immutable JAX pytree, and their loading from YAML.

A :class:`Robot` is data only: kinematics, dynamics, friction, spring and energy are
functions of ``(robot, state)`` (the brax/MJX split of model and state). Every numeric
parameter is a float64 leaf, so ``jax.grad`` differentiates an energy with respect to,
say, the spring preload (that is how :mod:`jaxpallet.calibrate` fits it).

Parameters come from ``configs/robot/<name>.yaml``, where each carries a unit and a source
(a table or equation of the paper, ``assumed`` or ``calibrated``); calibrated values are
read from the calibration file the robot config names.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet._pytree import field, pytree_dataclass
from jaxpallet.configs import CONFIG_DIR, as_plain, group_file, read_yaml
from jaxpallet.errors import ConfigError

JOINT_NAMES = ("waist", "shoulder", "elbow")
"""The three joints that carry energy, in the order of every (..., 3) array."""


@pytree_dataclass
class Geometry:
    """Link lengths and offsets (MODEL.md §1), metres."""

    shoulder_radius: jax.Array = field(rule="positive", unit="m")  # a
    shoulder_height: jax.Array = field(rule="positive", unit="m")  # h
    flange_radius: jax.Array = field(rule="nonnegative", unit="m")  # e_r
    flange_drop: jax.Array = field(rule="nonnegative", unit="m")  # e_z
    big_arm_length: jax.Array = field(rule="positive", unit="m")  # L2
    forearm_length: jax.Array = field(rule="positive", unit="m")  # L3
    drive_arm_length: jax.Array = field(rule="positive", unit="m")
    driving_link_length: jax.Array = field(rule="positive", unit="m")


@pytree_dataclass
class Bodies:
    """Masses and the turret's inertia (Table 8, MODEL.md §2)."""

    turret_mass: jax.Array = field(rule="positive", unit="kg")
    turret_izz: jax.Array = field(rule="positive", unit="kg m^2")
    big_arm_mass: jax.Array = field(rule="positive", unit="kg")
    forearm_mass: jax.Array = field(rule="positive", unit="kg")
    drive_arm_mass: jax.Array = field(rule="positive", unit="kg")
    driving_link_mass: jax.Array = field(rule="positive", unit="kg")
    end_effector_mass: jax.Array = field(rule="nonnegative", unit="kg")
    balancing_weight: jax.Array = field(rule="nonnegative", unit="kg")


@pytree_dataclass
class Friction:
    """Stribeck parameters per joint, shape (3,), on the motor shaft (Tables 2-4)."""

    coulomb: jax.Array = field(rule="nonnegative", unit="N m")  # Mfc, level at speed
    static: jax.Array = field(rule="nonnegative", unit="N m")  # Mfs, level at w = 0
    stribeck_velocity: jax.Array = field(rule="positive", unit="rad/s")  # ws
    viscous: jax.Array = field(rule="nonnegative", unit="N m s/rad")  # sigma


@pytree_dataclass
class Drive:
    """Reducers and motors (Table 7, §2.2.2).

    ``stages[j]`` lists joint j's reducer stage ratios from the motor side;
    ``stage_signs[j]`` has one sign per shaft (motor shaft first, output last).
    """

    gear_ratio: jax.Array = field(rule="positive", unit="1")
    stages: tuple[jax.Array, jax.Array, jax.Array] = field(rule="positive", unit="1")
    stage_signs: tuple[jax.Array, jax.Array, jax.Array] = field(rule="sign", unit="1")
    torque_constant: jax.Array = field(rule="positive", unit="N m/A")
    winding_resistance: jax.Array = field(rule="nonnegative", unit="ohm")


@pytree_dataclass
class Spring:
    """The shoulder's balance spring cylinder (Table 5, eq 38-48)."""

    inner_ring_stiffness: jax.Array = field(rule="positive", unit="N/m")
    inner_coils: jax.Array = field(rule="positive", unit="1")
    outer_ring_stiffness: jax.Array = field(rule="positive", unit="N/m")
    outer_coils: jax.Array = field(rule="positive", unit="1")
    base_distance: jax.Array = field(rule="positive", unit="m")  # d
    arm_distance: jax.Array = field(rule="positive", unit="m")  # l, the paper's L2 in eq 44
    preload: jax.Array = field(rule="nonnegative", unit="N")  # F0

    @property
    def stiffness(self) -> jax.Array:
        """Total stiffness K = K_I + K_O, N/m (eq 38-40)."""
        return self.inner_ring_stiffness / self.inner_coils + self.outer_ring_stiffness / self.outer_coils


@pytree_dataclass
class Robot:
    """All parameters of the MD1200-YJ model. Leaves are float64 arrays."""

    gravity: jax.Array = field(rule="positive", unit="m/s^2")
    geometry: Geometry = field()
    bodies: Bodies = field()
    friction: Friction = field()
    drive: Drive = field()
    spring: Spring = field()
    name: str = field(static=True, default="robot")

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


_SECTIONS = {"geometry": Geometry, "bodies": Bodies, "friction": Friction, "spring": Spring}
_DRIVE_LISTS = {"stages": "{joint}_stages", "stage_signs": "{joint}_stage_signs"}


# ----------------------------------------------------------------------------- validation


def _check_leaf(path: str, value: Any, rule: str | None, unit: str) -> None:
    arr = np.asarray(value, dtype=float)
    unit_txt = f" {unit}" if unit and unit != "1" else ""
    shown = arr.tolist()
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{path} = {shown}{unit_txt} is not a finite number")
    if rule == "positive" and not np.all(arr > 0):
        raise ConfigError(f"{path} = {shown}{unit_txt} must be > 0")
    if rule == "nonnegative" and not np.all(arr >= 0):
        raise ConfigError(f"{path} = {shown}{unit_txt} must be >= 0")
    if rule == "sign" and not np.all(np.isin(arr, (-1.0, 0.0, 1.0))):
        raise ConfigError(f"{path} = {shown} must hold only -1, 0 or +1")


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
                _check_leaf(f"{sub}[{j}]", item, f.metadata.get("rule"), f.metadata.get("unit", ""))
        else:
            _check_leaf(sub, value, f.metadata.get("rule"), f.metadata.get("unit", ""))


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


# ----------------------------------------------------------------------------- loading


def read_calibration(cfg: Mapping, config_dir: Path = CONFIG_DIR) -> dict:
    """The calibration file named by a robot config, or ``{}`` when there is none."""
    name = cfg.get("calibration")
    if not name:
        return {}
    path = Path(name) if Path(name).is_absolute() else config_dir / "robot" / name
    if not path.exists():
        return {}
    return read_yaml(path, "calibration")


def _value(cfg: Mapping, section: str, key: str, fitted: Mapping) -> Any:
    path = f"robot.{section}.{key}" if section else f"robot.{key}"
    node = cfg.get(section, {}) if section else cfg
    if not isinstance(node, Mapping) or key not in node:
        raise ConfigError(f"{path} is missing from the robot config")
    entry = node[key]
    value = entry.get("value") if isinstance(entry, Mapping) else entry
    if value is None:
        fit = fitted.get(f"{section}.{key}")
        if fit is None:
            raise ConfigError(
                f"{path} has no value: it is calibrated, and the calibration file has none (run `python -m jaxpallet.calibrate`)"
            )
        value = fit["value"] if isinstance(fit, Mapping) else fit
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError(f"{path} = {value!r} is not a number") from None
    return jnp.asarray(arr)


def robot_from_config(cfg: Mapping, config_dir: Path = CONFIG_DIR) -> Robot:
    """Build and validate a :class:`Robot` from a robot config mapping (YAML or Hydra).

    Args:
      cfg: the contents of ``configs/robot/<name>.yaml`` (a dict or an OmegaConf node);
        its ``overrides`` key may name a YAML file of ``{section.key: value}`` to apply.
      config_dir: root of the config tree, for the calibration file.

    Raises:
      ConfigError: a parameter is missing, not a number, or out of range.
    """
    cfg = as_plain(cfg)
    if cfg.get("overrides"):
        cfg = _apply_override_file(cfg, Path(str(cfg["overrides"])))
    fitted = read_calibration(cfg, config_dir).get("fitted", {})
    sections = {
        name: cls(**{f.name: _value(cfg, name, f.name, fitted) for f in dataclasses.fields(cls)}) for name, cls in _SECTIONS.items()
    }
    drive = Drive(
        gear_ratio=_value(cfg, "drive", "gear_ratio", fitted),
        stages=tuple(_value(cfg, "drive", f"{j}_stages", fitted) for j in JOINT_NAMES),
        stage_signs=tuple(_value(cfg, "drive", f"{j}_stage_signs", fitted) for j in JOINT_NAMES),
        torque_constant=_value(cfg, "drive", "torque_constant", fitted),
        winding_resistance=_value(cfg, "drive", "winding_resistance", fitted),
    )
    robot = Robot(gravity=_value(cfg, "", "gravity", fitted), drive=drive, name=str(cfg.get("name", "robot")), **sections)
    return validate_robot(robot)


def _apply_override_file(cfg: dict, path: Path) -> dict:
    """Set the ``{section.key: value}`` of an override file (e.g. identified friction)."""
    import copy

    doc = read_yaml(path, "robot override")
    overrides = doc.get("overrides", doc)
    if not isinstance(overrides, dict):
        raise ConfigError(f"robot override file {path} has no mapping of overrides")
    cfg = copy.deepcopy(cfg)
    for dotted, value in overrides.items():
        section = dotted.rpartition(".")[0]
        if section and section not in cfg:
            raise ConfigError(f"robot override file {path}: {dotted!r} names no robot parameter")
        set_parameter(cfg, dotted, value)
    return cfg


def robot_config(name: str = "md1200yj", config_dir: Path = CONFIG_DIR) -> dict:
    """The raw robot config ``configs/robot/<name>.yaml`` as a dict."""
    return read_yaml(group_file("robot", name, config_dir), "robot config")


def set_parameter(cfg: dict, dotted: str, value: Any) -> dict:
    """Set ``cfg[section][key]['value']`` for a dotted name such as ``"spring.preload"``."""
    section, _, key = dotted.rpartition(".")
    node = cfg.setdefault(section, {}) if section else cfg
    entry = node.get(key)
    if isinstance(entry, dict):
        entry["value"] = value
    else:
        node[key] = {"value": value}
    return cfg


def load_robot(
    name: str = "md1200yj",
    overrides: Mapping[str, Any] | None = None,
    overrides_file: str | Path | None = None,
    config_dir: Path = CONFIG_DIR,
) -> Robot:
    """Load a robot by name from ``configs/robot/<name>.yaml``.

    Args:
      name: the robot config's name.
      overrides: ``{"section.key": value}`` set before validation, e.g.
        ``{"spring.preload": 3000.0}``; they win over the calibration file.
      overrides_file: a YAML file of such overrides (``identify`` writes one), applied
        before ``overrides``.

    Returns:
      the validated :class:`Robot`, float64 leaves.
    """
    cfg = robot_config(name, config_dir)
    if overrides_file is not None:
        cfg = _apply_override_file(cfg, Path(overrides_file))
    for dotted, value in (overrides or {}).items():
        set_parameter(cfg, dotted, value)
    return robot_from_config(cfg, config_dir)


__all__ = [
    "CONFIG_DIR",
    "JOINT_NAMES",
    "Bodies",
    "Drive",
    "Friction",
    "Geometry",
    "Robot",
    "Spring",
    "load_robot",
    "robot_config",
    "robot_from_config",
    "set_parameter",
    "validate_robot",
]
