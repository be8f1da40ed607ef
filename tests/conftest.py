"""Shared fixtures. Strict JAX: float64, and implicit rank promotion is an error. The tests
read and lower a copy of the best-known table, never the package's own."""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from pathlib import Path

import jax
import pytest

import jaxpallet as jp
from jaxpallet.plan import best_known

jax.config.update("jax_numpy_rank_promotion", "raise")

_TABLE = Path(tempfile.mkdtemp(prefix="jaxpallet-best-known-"))
shutil.copy(best_known.PACKAGED, _TABLE / "best_known.csv")
shutil.copytree(best_known.PACKAGED.parent / "best_known", _TABLE / "best_known")
os.environ["JAXPALLET_BEST_KNOWN"] = str(_TABLE / "best_known.csv")
atexit.register(shutil.rmtree, _TABLE, True)


@pytest.fixture(scope="session")
def robot() -> jp.Robot:
    """The calibrated MD1200-YJ, as `make run` uses it."""
    return jp.load_robot("md1200yj")


@pytest.fixture(scope="session")
def task() -> jp.Task:
    return jp.load_task("paper")


@pytest.fixture(scope="session")
def boundary(robot, task):
    return jp.joint_boundary(robot, task)


@pytest.fixture(scope="session")
def problem8(robot, task):
    """The paper's task at M = 8 (no limits enforced), 1000 samples."""
    return jp.make_problem(robot, task, 8)


@pytest.fixture(scope="session")
def start(robot, task, problem8):
    """Its 3-4-5 start."""
    return jp.polynomial_start(robot, task, problem8)


@pytest.fixture(scope="session")
def motion345(robot, task, boundary):
    """The paper's 3-4-5 motion on the default midpoint grid."""
    q0, qf = boundary
    grid = jp.TimeGrid.midpoint(task.duration, 1000)
    return grid, jp.poly345(q0, qf, task.duration, grid.t)


class CompileCounter:
    """Counts XLA backend compilations while active (jax.monitoring events)."""

    EVENT = "/jax/core/compile/backend_compile_duration"

    def __init__(self):
        self.count = 0

    def _listener(self, event, duration, **kwargs):
        if event == self.EVENT:
            self.count += 1

    def __enter__(self):
        jax.monitoring.register_event_duration_secs_listener(self._listener)
        return self

    def __exit__(self, *exc):
        jax.monitoring.unregister_event_duration_listener(self._listener)


@pytest.fixture
def count_compiles():
    return CompileCounter


def _cli_in_process(*args: str) -> tuple[int, list[str]]:
    """``python -m jaxpallet ARGS`` in this process (no interpreter to start, JAX's programs
    already compiled): its exit status and the lines it wrote to stderr. The command line's
    own path (Hydra's app, ``sys.exit``) is tested in a process of its own by
    ``tests/test_config.py``."""
    import contextlib
    import io

    from jaxpallet.cli import compose_config, exit_on_error, run

    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        status = exit_on_error(lambda: run(compose_config(list(args))))
    return status, err.getvalue().strip().splitlines()


@pytest.fixture(scope="session")
def cli():
    """:func:`_cli_in_process`: ``cli("key=value", ...)`` -> (exit status, stderr lines)."""
    return _cli_in_process
