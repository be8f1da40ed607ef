"""The config tree on disk: where it is, and reading its YAML files."""

from __future__ import annotations

import os
from pathlib import Path

import yaml

from jaxpallet.errors import ConfigError
from jaxpallet.spec import plain

CONFIG_DIR = Path(os.environ.get("JAXPALLET_CONFIGS") or Path(__file__).resolve().parents[1] / "configs")
"""Root of the config tree: the package's ``configs`` folder (in a checkout a link to the
repository's top-level ``configs/``; in a wheel, a copy of it), or the folder named by the
``JAXPALLET_CONFIGS`` environment variable."""


def read_yaml(path: Path, what: str) -> dict:
    """A YAML file that must hold a mapping; any problem is a one-line ConfigError."""
    try:
        with open(path, encoding="utf-8") as fh:
            data = yaml.safe_load(fh)
    except FileNotFoundError:
        raise ConfigError(f"{what} file {path} does not exist") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{what} file {path} is not a text file") from None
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


def load_preset(group: str, name: str, config_dir: Path = CONFIG_DIR) -> dict:
    """``configs/<group>/<name>.yaml`` as a plain dict (a search preset, a trajectory, ...)."""
    from omegaconf import OmegaConf

    return plain(OmegaConf.load(group_file(group, name, config_dir)))
