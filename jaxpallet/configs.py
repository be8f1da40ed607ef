"""The config tree on disk, and the small checks every config reader shares."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from jaxpallet.errors import ConfigError

CONFIG_DIR = Path(os.environ.get("JAXPALLET_CONFIGS", Path(__file__).resolve().parent.parent / "configs"))
"""Root of the config tree (override with the ``JAXPALLET_CONFIGS`` environment variable)."""


def as_plain(cfg: Any) -> Any:
    """OmegaConf containers to plain dicts and lists (no-op for plain data)."""
    from omegaconf import DictConfig, ListConfig, OmegaConf

    if isinstance(cfg, DictConfig | ListConfig):
        return OmegaConf.to_container(cfg, resolve=True)
    return cfg


def read_yaml(path: Path, what: str) -> dict:
    """A YAML file that must hold a mapping; any problem is a one-line ConfigError."""
    try:
        with open(path) as fh:
            data = yaml.safe_load(fh)
    except FileNotFoundError:
        raise ConfigError(f"{what} file {path} does not exist") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{what} file {path} is not valid YAML: {str(exc).splitlines()[0]}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{what} file {path} does not hold a mapping")
    return data


def group_file(group: str, name: str, config_dir: Path = CONFIG_DIR) -> Path:
    """``configs/<group>/<name>.yaml``; a name that is not there is an error listing those that are."""
    path = config_dir / group / f"{name}.yaml"
    if not path.exists():
        known = sorted(p.stem for p in (config_dir / group).glob("*.yaml"))
        raise ConfigError(f"{group} {name!r} is not in {config_dir / group} (known: {', '.join(known)})")
    return path


def reject_unknown_keys(cls: type, cfg: Mapping[str, Any], prefix: str, what: str) -> None:
    """A key of ``cfg`` that names no field of dataclass ``cls`` is an error naming it."""
    known = {f.name for f in dataclasses.fields(cls)}
    extra = sorted(set(cfg) - known)
    if extra:
        raise ConfigError(f"{prefix}.{extra[0]} is not a {what} (known: {', '.join(sorted(known))})")
