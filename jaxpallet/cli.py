"""The command line: ``python -m jaxpallet`` / ``jaxpallet`` (a Hydra app).

A thin ``@hydra.main`` entry point around :func:`run`, a pure function of the composed
config that dispatches on ``cfg.job`` to the jobs in :mod:`jaxpallet.jobs`. Bad input ends
the program with a one-line ``error: ...`` on stderr and exit status 2.
"""

from __future__ import annotations

import logging
import sys
from collections.abc import Callable, Sequence
from typing import Any

import hydra
from omegaconf import DictConfig

from jaxpallet.errors import JaxpalletError
from jaxpallet.io.configs import CONFIG_DIR


def compose_config(overrides: Sequence[str] = (), config_name: str = "config") -> DictConfig:
    """Compose the config tree outside ``@hydra.main`` (tests, notebooks)."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    if GlobalHydra.instance().is_initialized():
        GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONFIG_DIR), version_base="1.3"):
        return compose(config_name=config_name, overrides=list(overrides))


def exit_on_error(fn: Callable[[], Any]) -> int:
    """Run ``fn``; on bad input print one line to stderr and return 2."""
    try:
        fn()
    except JaxpalletError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted: finished work is saved; rerun the same command to resume", file=sys.stderr)
        return 130
    return 0


def _jobs() -> dict[str, Callable[[DictConfig], Any]]:
    from jaxpallet.jobs import atlas, calibrate, export, identify, jerk_front, optimize, pallet, sweep, time_energy, validate

    return {
        "optimize": optimize.run,
        "calibrate": calibrate.run,
        "sweep": sweep.run,
        "sweep_point": sweep.run_point,
        "sweep_report": sweep.run_report,
        "identify": identify.run,
        "validate": validate.run,
        "jerk_front": jerk_front.run,
        "export": export.run,
        "pallet": pallet.run,
        "time_energy": time_energy.run,
        "atlas": atlas.run,
    }


def run(cfg: DictConfig) -> Any:
    """Run the job ``cfg.job`` on a composed config and return its results."""
    from jaxpallet._cache import default_cache_dir, set_compilation_cache
    from jaxpallet.spec import Flag, check_value

    use_cache = check_value("compilation_cache", cfg.get("compilation_cache", True), Flag())
    set_compilation_cache(default_cache_dir() if use_cache else None)
    jobs = _jobs()
    job = cfg.get("job")
    if job not in jobs:
        raise JaxpalletError(f"job = {job!r} is not one of {', '.join(sorted(jobs))}")
    return jobs[job](cfg)


def run_saved(path: str) -> int:
    """Run the job of a composed config saved as YAML (a job's background pass,
    :mod:`jaxpallet.jobs.background`); returns the exit status, as the command's."""
    from omegaconf import OmegaConf

    return exit_on_error(lambda: run(OmegaConf.load(path)))


@hydra.main(version_base="1.3", config_path=str(CONFIG_DIR), config_name="config")
def _hydra_main(cfg: DictConfig) -> None:
    for noisy in ("jax._src.xla_bridge", "matplotlib"):  # "no TPU", font-cache notices
        logging.getLogger(noisy).setLevel(logging.WARNING)
    status = exit_on_error(lambda: run(cfg))
    if status:
        sys.exit(status)


def main() -> None:
    """Console-script entry point."""
    _hydra_main()
