"""A job's second pass in a process of its own: the command answers, the improvement goes on.

:func:`start` saves the composed config (with ``improving: true``) in
``<out>/background/config.yaml`` and starts ``python -c 'jaxpallet.cli.run_saved(...)'``
on it in a new session, at a lower priority (``nice`` +10, so that what the user runs next
keeps the cores first), its output in ``<out>/background/log.txt``. Its state is
``<out>/background/status.json``: ``running`` (with its pid), then ``done`` or
``failed`` (with the error), written by the pass itself (:func:`finish`). A command run
again while a pass of the same folder runs starts none. Stopping a pass (``kill <pid>``)
loses nothing: what it planned is saved as it goes and the same command resumes it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from jaxpallet.io.files import atomic_write

NICE = 10
"""The pass's priority below the command's (``os.nice``)."""
RUNNER = f"import os, sys; os.nice({NICE}); from jaxpallet.cli import run_saved; sys.exit(run_saved(sys.argv[1]))"
"""What the pass's process runs: the job of a saved config (:func:`jaxpallet.cli.run_saved`),
at a lower priority (set in the process itself: a ``fork`` of the command's threads must
run no Python)."""


def folder(out: Path) -> Path:
    """Where a job's background pass keeps its config, log and status."""
    return Path(out) / "background"


def status(out: Path) -> dict[str, Any] | None:
    """The pass's ``status.json`` (None: no pass was started in ``out``)."""
    path = folder(out) / "status.json"
    return json.loads(path.read_text(encoding="utf-8")) if path.is_file() else None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)  # (signal 0: only whether it exists; PermissionError: it does, another user's)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    return True


def running(out: Path) -> int | None:
    """The pid of the pass running in ``out`` (None: none runs)."""
    state = status(out)
    if state is None or state.get("state") != "running":
        return None
    pid = int(state["pid"])
    return pid if _alive(pid) else None


def _write(out: Path, **state: Any) -> None:
    atomic_write(folder(out) / "status.json", json.dumps({**state, "time": time.time()}, indent=1))


def start(cfg: Any, out: Path, say: Callable[[str], None]) -> int:
    """Start the background pass of ``cfg``'s job in ``out`` (see the module docstring),
    unless one runs there already; returns its pid."""
    pid = running(out)
    if pid is not None:
        say(f"[background] the improvement of {out} already runs (pid {pid}); its log: {folder(out) / 'log.txt'}")
        return pid
    data = OmegaConf.to_container(cfg, resolve=True)
    data.update(improving=True, output_dir=str(Path(out).resolve()))
    path = folder(out) / "config.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, OmegaConf.to_yaml(OmegaConf.create(data)))
    with open(folder(out) / "log.txt", "ab") as log:
        child = subprocess.Popen(
            [sys.executable, "-c", RUNNER, str(path)],
            stdin=subprocess.DEVNULL,
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
    _write(out, state="running", pid=child.pid, started=time.time())
    return child.pid


def finish(out: Path, error: str | None = None) -> None:
    """Mark the pass in ``out`` done (or failed, with ``error``): called by the pass itself."""
    _write(out, state="done" if error is None else "failed", pid=os.getpid(), **({} if error is None else {"error": error}))


def wait(out: Path, timeout: float = 3600.0, poll: float = 1.0) -> dict[str, Any]:
    """Wait for the pass in ``out`` to end; returns its status (``TimeoutError`` after ``timeout`` s)."""
    t0 = time.monotonic()
    while running(out) is not None:
        if time.monotonic() - t0 > timeout:
            raise TimeoutError(f"the background pass of {out} still runs after {timeout:g} s")
        time.sleep(poll)
    return status(out) or {}


__all__ = ["finish", "folder", "running", "start", "status", "wait"]
