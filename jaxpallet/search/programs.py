"""The searches' compiled programs: one cache, keyed by what the program is.

A program is built by a *builder*, a plain function of static settings (an optimizer and
its memory, a dimension, a batch width) that returns the function to compile. Settings
that only change numbers (a smoothing width, a step count, a tolerance) are *arguments*
of the program instead, so that one program serves them all. :func:`compiled` lowers and
compiles a program ahead of time for the arguments' shapes, with :func:`compiler_options`,
and keeps the executable under (the builder's qualified name, its settings, the arguments'
tree structure, shapes and dtypes): two programs share an entry only when they are the same
program for the same shapes, so a key can never return another program's executable.
Nothing else caches programs in memory (builders are not memoised, ``jax.jit`` is used only
to lower). JAX's persistent cache (:mod:`jaxpallet._cache`) then keeps the compiled code on
disk between processes, keyed by the program's HLO.

The cache is shared by threads: a program that one thread is compiling is waited for, not
compiled again. :func:`prefetch` compiles a program in a background thread while the
caller goes on (the next stage's program while this stage runs: XLA compiles on one core,
a search runs on the other); :func:`in_parallel` runs independent calls (a portfolio's
members) on the machine's cores. What a run compiled is counted from JAX's own events
(:mod:`jaxpallet._compiles`), not timed here.
"""

from __future__ import annotations

import concurrent.futures
import functools
import os
import threading
import time
from collections.abc import Callable, Hashable, Sequence
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet._cache import OFF
from jaxpallet.records import Timing

_PROGRAMS: dict[tuple, Any] = {}

XLA_OPTIONS = {"xla_cpu_experimental_ynn_fusion_type": "LIBRARY_FUSION_TYPE_INDIVIDUAL_DOT"}
"""XLA options the searches compile with (where this jaxlib knows them): YNNPACK for each
matrix product alone, nothing fused into it.

What the evaluator's speed rests on is that XLA:CPU runs the whole model (synthesis
products aside) and its integrals in one fused loop over the samples, so that nothing the
model computes per sample goes to memory. Two things split that loop, and both have:

- *A library fusion that takes the model's first operations.* XLA's default hands
  reductions to YNNPACK; ``LIBRARY_FUSION_TYPE_DOT`` (this option's value until issue 29)
  hands it matrix products together with the elementwise operations that consume them.
  The synthesis products' results q, q̇, q̈ feed the dynamics: with the closed-form
  Euler-Lagrange torques (commit e7f54e8), ``H11 θ̈1 + …`` is such a consumer, so YNNPACK
  took it into the product, and everything it needs (H11 from cos θ2, sin θ2, …) had to
  be written to memory by loops of its own, the cosines recomputed in several (894
  bytes and 33 transcendentals per trajectory-sample at population 50, M = 8, against
  256 and 12 with ``INDIVIDUAL_DOT`` at the same commit).
- *Several reductions over the samples.* Values that feed two reductions are computed in
  each one's loop or, when costly (a cosine), written to memory once for both. The
  joints' range penalty (commit cc46864) added four sums beside the energy integral (1013
  bytes per sample at HEAD before issue 29); the constrained fitness had one reduction per
  limit row (1077 bytes). One reduction now takes all of them
  (:func:`jaxpallet.motion.grid.sum_and_peak`).

With both: 287 bytes per sample in float64 (population 50, M = 8, limits off), 312 under
the default limits, 453 at M = 600 with population 1000; in float32, the searches' own
precision (:class:`~jaxpallet.search.layout.PopulationLayout`), 144, 156 and 232. ``tests/test_evaluator.py`` bounds these
(XLA's cost analysis, :mod:`jaxpallet.search.cost`), so a change that splits the loop again
fails CI; experiments/bench/evaluator.py measures the throughput (``--xla-defaults``: JAX's
defaults, ``--baseline``: an earlier checkout). A setting of the same option in
``XLA_FLAGS`` wins."""


@functools.cache
def compiler_options() -> dict[str, str]:
    """:data:`XLA_OPTIONS` less those ``XLA_FLAGS`` sets, or none if this jaxlib rejects
    them or ``JAXPALLET_XLA_OPTIONS=off`` (JAX's defaults, e.g. to compare)."""
    if os.environ.get("JAXPALLET_XLA_OPTIONS", "").strip().lower() in OFF:
        return {}
    flags = os.environ.get("XLA_FLAGS", "")
    options = {k: v for k, v in XLA_OPTIONS.items() if k not in flags}
    if not options:
        return {}
    try:
        jax.jit(lambda x: x + 1.0).lower(jnp.zeros(())).compile(compiler_options=options)
    except Exception:  # an option this jaxlib does not know: compile with its defaults
        return {}
    return options


def signature(tree: Any) -> tuple:
    """Tree structure (static fields included) and leaf shapes and dtypes."""
    leaves, treedef = jax.tree_util.tree_flatten(tree)
    return treedef, tuple((np.shape(x), str(_dtype(x))) for x in leaves)


def _dtype(x: Any) -> np.dtype:
    """The dtype a leaf has as a program's argument, without copying it to the device (a
    host array of tens of MB took longer to copy than the program it keyed ran)."""
    if isinstance(x, jax.Array):
        return x.dtype
    return jax.dtypes.canonicalize_dtype(x.dtype) if hasattr(x, "dtype") else jnp.asarray(x).dtype


def _key(build: Callable[..., Callable], settings: tuple[Hashable, ...], args: tuple) -> tuple:
    return (build.__module__, build.__qualname__, settings, signature(args))


_LOCK = threading.Lock()
_BACKGROUND = concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="jaxpallet-compile")


def _compile(build: Callable[..., Callable], settings: tuple[Hashable, ...], args: tuple, rank_promotion: bool) -> Any:
    with jax.numpy_rank_promotion("allow" if rank_promotion else jax.config.jax_numpy_rank_promotion):
        return jax.jit(build(*settings)).lower(*args).compile(compiler_options=compiler_options() or None)


def _entry(build: Callable[..., Callable], settings: tuple[Hashable, ...], args: tuple, rank_promotion: bool, background: bool):
    """The cache entry (a future of the executable) of a program, compiling it (here, or in
    the background thread) when no thread has yet."""
    key = _key(build, settings, args)
    with _LOCK:
        entry = _PROGRAMS.get(key)
        if entry is not None:
            return entry
        entry = concurrent.futures.Future()
        _PROGRAMS[key] = entry

    def work():
        try:
            entry.set_result(_compile(build, settings, args, rank_promotion))
        except BaseException as error:  # the waiting caller raises it
            with _LOCK:
                _PROGRAMS.pop(key, None)
            entry.set_exception(error)

    if background:
        _BACKGROUND.submit(work)
    else:
        work()
    return entry


def compiled(build: Callable[..., Callable], settings: tuple[Hashable, ...], *args: Any, rank_promotion: bool = False) -> Any:
    """The executable of ``build(*settings)`` for ``args``: from the cache, from a compile
    in flight (waited for), or compiled now.

    ``rank_promotion``: allow implicit rank promotion while tracing (evosax's own code
    relies on it; the package's tests make it an error)."""
    return _entry(build, settings, args, rank_promotion, background=False).result()


def prefetch(build: Callable[..., Callable], settings: tuple[Hashable, ...], *args: Any, rank_promotion: bool = False) -> None:
    """Start compiling a program in the background (nothing if it is cached or in flight):
    a later :func:`compiled` of the same program and shapes takes it from there."""
    _entry(build, settings, args, rank_promotion, background=True)


def run_timed(executable: Any, *args: Any) -> tuple[Any, float]:
    """Run an executable; the result as host arrays and the seconds it took."""
    t0 = time.perf_counter()
    out = jax.tree_util.tree_map(np.asarray, jax.block_until_ready(executable(*args)))
    return out, time.perf_counter() - t0


def run_program(
    build: Callable[..., Callable], settings: tuple[Hashable, ...], *args: Any, rank_promotion: bool = False
) -> tuple[Any, Timing]:
    """Compile (or fetch) and run a program: its result (host arrays) and its :class:`Timing`
    (the run; compiles are counted by the run's compile log)."""
    executable = compiled(build, settings, *args, rank_promotion=rank_promotion)
    out, run_s = run_timed(executable, *args)
    return out, Timing(run_s=run_s)


def workers() -> int:
    """Threads for independent runs: the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def in_parallel(calls: Sequence[Callable[[], Any]]) -> list[Any]:
    """The results of independent calls, run on :func:`workers` threads (a compiled
    program runs outside Python's lock, so they share the cores), in order."""
    if len(calls) <= 1 or workers() == 1:
        return [call() for call in calls]
    with concurrent.futures.ThreadPoolExecutor(max_workers=min(len(calls), workers()), thread_name_prefix="jaxpallet-run") as pool:
        return [f.result() for f in [pool.submit(call) for call in calls]]
