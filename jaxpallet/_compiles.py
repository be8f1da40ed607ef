"""What a job compiled: XLA programs and their seconds, from JAX's own events.

JAX reports every compilation through :mod:`jax.monitoring`: the backend compile of an XLA
program (``/jax/core/compile/backend_compile_duration``, a persistent-cache load
included), a persistent-cache hit (``/jax/compilation_cache/cache_hits``, just before that
compile event, on the same thread), tracing to a jaxpr and lowering to MLIR. One listener
is registered on first use; :func:`compile_log` opens a :class:`CompileLog` that every
compile event of any thread adds to while it is open (nested logs each count), so a job
says exactly how many programs it compiled, in how many seconds, and how many it loaded
from the persistent cache (:mod:`jaxpallet._cache`) instead.
"""

from __future__ import annotations

import contextlib
import dataclasses
import threading
from collections.abc import Iterator

from jax import monitoring

BACKEND_COMPILE = "/jax/core/compile/backend_compile_duration"
CACHE_HIT = "/jax/compilation_cache/cache_hits"
TRACE = ("/jax/core/compile/jaxpr_trace_duration", "/jax/core/compile/jaxpr_to_mlir_module_duration")


@dataclasses.dataclass
class CompileLog:
    """Compile events counted while the log is open.

    programs: XLA programs compiled (not found in the persistent cache); compile_s: their
    backend compile seconds; cache_hits: programs loaded from the persistent cache instead,
    cache_s: the seconds loading them took; trace_s: seconds tracing Python functions to
    jaxprs and lowering them to MLIR (every jit's first call, hit or not); names, loaded:
    (program, seconds) of each program compiled, and of each loaded from the cache."""

    programs: int = 0
    compile_s: float = 0.0
    cache_hits: int = 0
    cache_s: float = 0.0
    trace_s: float = 0.0
    names: list[tuple[str, float]] = dataclasses.field(default_factory=list)
    loaded: list[tuple[str, float]] = dataclasses.field(default_factory=list)

    def describe(self) -> str:
        """``compiled 3 programs in 12.1 s, 5 from the cache``."""
        text = f"compiled {self.programs} program{'s' if self.programs != 1 else ''} in {self.compile_s:.1f} s"
        return text + (f", {self.cache_hits} from the cache" if self.cache_hits else "")


_OPEN: list[CompileLog] = []
_LOCK = threading.Lock()
_THREAD = threading.local()
_REGISTERED = False


def _on_event(event: str, **kwargs) -> None:
    if event == CACHE_HIT:
        _THREAD.hit = True


def _on_duration(event: str, seconds: float, **kwargs) -> None:
    if event == BACKEND_COMPILE:
        hit, _THREAD.hit = getattr(_THREAD, "hit", False), False
        name = str(kwargs.get("fun_name", ""))
        with _LOCK:
            for log in _OPEN:
                if hit:
                    log.cache_hits += 1
                    log.cache_s += seconds
                    log.loaded.append((name, seconds))
                else:
                    log.programs += 1
                    log.compile_s += seconds
                    log.names.append((name, seconds))
    elif event in TRACE:
        with _LOCK:
            for log in _OPEN:
                log.trace_s += seconds


def _register() -> None:
    global _REGISTERED
    with _LOCK:
        if not _REGISTERED:
            monitoring.register_event_listener(_on_event)
            monitoring.register_event_duration_secs_listener(_on_duration)
            _REGISTERED = True


@contextlib.contextmanager
def compile_log() -> Iterator[CompileLog]:
    """Count the compile events of every thread while the block runs."""
    _register()
    log = CompileLog()
    with _LOCK:
        _OPEN.append(log)
    try:
        yield log
    finally:
        with _LOCK:  # by identity: two threads' logs may be equal (both empty), and each must remove its own
            del _OPEN[next(i for i, other in enumerate(_OPEN) if other is log)]


REPORT_ENV = "JAXPALLET_COMPILE_REPORT"
"""Set to a file name, every jaxpallet process appends one JSON line to it at exit: its
wall seconds since import and what it compiled (programs, seconds, cache hits), so that a
command of many processes (``make test`` with its workers) can be counted whole
(``experiments/bench/cold.py``)."""


def report_at_exit() -> None:
    """With :data:`REPORT_ENV` set, count this whole process's compiles and append them to
    that file at exit."""
    import atexit
    import json
    import os
    import time

    path = os.environ.get(REPORT_ENV)
    if not path:
        return
    _register()
    log, started = CompileLog(), time.perf_counter()
    with _LOCK:
        _OPEN.append(log)

    def write() -> None:
        line = {"pid": os.getpid(), "wall_s": time.perf_counter() - started, "programs": log.programs, "compile_s": log.compile_s}
        line.update(cache_hits=log.cache_hits, cache_s=log.cache_s, trace_s=log.trace_s)
        with open(path, "a", encoding="utf-8") as fh:
            fh.write(json.dumps(line) + "\n")

    atexit.register(write)
