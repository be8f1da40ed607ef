"""Loading the robot from ``configs/robot/<name>.yaml``: values, calibration, overrides.

Each parameter is ``{value, unit, source}`` in the robot config (a table or equation of
the paper, ``assumed`` or ``calibrated``); calibrated values are ``null`` there and read
from the calibration file the robot config names (written by ``experiment=calibrate``). An
override file (``robot.overrides``, e.g. identified friction) and ``{"section.key": value}``
overrides are applied before validation.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import jax.numpy as jnp
import numpy as np

from jaxpallet.errors import ConfigError
from jaxpallet.io.configs import CONFIG_DIR, group_file, read_yaml
from jaxpallet.model.geometry import RANGE_NAMES, JointRanges
from jaxpallet.model.robot import JOINT_NAMES, SECTIONS, Drive, Robot, validate_robot
from jaxpallet.spec import plain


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
                f"{path} has no value: it is calibrated, and the calibration file has none (run `python -m jaxpallet experiment=calibrate`)"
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
    cfg = plain(cfg)
    if cfg.get("overrides"):
        cfg = _apply_override_file(cfg, Path(str(cfg["overrides"])))
    fitted = read_calibration(cfg, config_dir).get("fitted", {})
    sections = {name: cls(**{f.name: _value(cfg, name, f.name, fitted) for f in dataclasses.fields(cls)}) for name, cls in SECTIONS.items()}
    drive = Drive(
        gear_ratio=_value(cfg, "drive", "gear_ratio", fitted),
        stages=tuple(_value(cfg, "drive", f"{j}_stages", fitted) for j in JOINT_NAMES),
        stage_signs=tuple(_value(cfg, "drive", f"{j}_stage_signs", fitted) for j in JOINT_NAMES),
        torque_constant=_value(cfg, "drive", "torque_constant", fitted),
        winding_resistance=_value(cfg, "drive", "winding_resistance", fitted),
    )
    robot = Robot(
        gravity=_value(cfg, "", "gravity", fitted), drive=drive, name=str(cfg.get("name", "robot")), ranges=_ranges(cfg), **sections
    )
    return validate_robot(robot)


def _ranges(cfg: Mapping) -> JointRanges:
    """The joints' ranges of a robot config (``ranges.low``, ``ranges.high``, rad, five
    each: θ1, θ2, θ3, θ3 − θ2, θ4); the defaults of :class:`JointRanges` without them."""
    node = cfg.get("ranges")
    if not node:
        return JointRanges()
    low, high = (np.asarray(_value(cfg, "ranges", key, {}), dtype=float).reshape(-1) for key in ("low", "high"))
    if low.shape != (5,) or high.shape != (5,):
        raise ConfigError(f"robot.ranges: low and high need 5 angles each ({', '.join(RANGE_NAMES)}), rad")
    for name, lo, hi in zip(RANGE_NAMES, low, high, strict=True):
        if not lo < hi:
            raise ConfigError(f"robot.ranges: the range of {name}, [{lo:g}, {hi:g}] rad, is empty")
    return JointRanges(low=tuple(low.tolist()), high=tuple(high.tolist()))


def _apply_override_file(cfg: dict, path: Path) -> dict:
    """Set the ``{section.key: value}`` of an override file (e.g. identified friction)."""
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
    "load_robot",
    "read_calibration",
    "robot_config",
    "robot_from_config",
    "robot_from_parameters",
    "robot_parameters",
    "set_parameter",
]


def robot_parameters(robot: Robot) -> dict[str, Any]:
    """Every parameter of a robot by config name, ``{"section.key": value}`` (plain lists),
    with ``name``: what results files store so that a result can be rebuilt exactly."""
    out: dict[str, Any] = {"name": robot.name, "gravity": float(robot.gravity)}
    for section in SECTIONS:
        node = getattr(robot, section)
        for f in dataclasses.fields(node):
            out[f"{section}.{f.name}"] = np.asarray(getattr(node, f.name)).tolist()
    d = robot.drive
    for key in ("gear_ratio", "torque_constant", "winding_resistance"):
        out[f"drive.{key}"] = np.asarray(getattr(d, key)).tolist()
    for j, stages, signs in zip(JOINT_NAMES, d.stages, d.stage_signs, strict=True):
        out[f"drive.{j}_stages"] = np.asarray(stages).tolist()
        out[f"drive.{j}_stage_signs"] = np.asarray(signs).tolist()
    out["ranges.low"], out["ranges.high"] = list(robot.ranges.low), list(robot.ranges.high)
    return out


def robot_from_parameters(params: Mapping[str, Any], config_dir: Path = CONFIG_DIR) -> Robot:
    """The robot that :func:`robot_parameters` described (its config file supplies units,
    sources and anything the parameters lack)."""
    params = dict(params)
    name = str(params.pop("name", "md1200yj"))
    try:
        cfg = robot_config(name, config_dir)
    except ConfigError:
        cfg = robot_config("md1200yj", config_dir)
    for dotted, value in params.items():
        set_parameter(cfg, dotted, value)
    cfg["name"] = name
    return robot_from_config(cfg, config_dir)
