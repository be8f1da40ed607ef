"""The searches' compiled programs: one cache, keyed by what the program is.

A program is built by a *builder*, a plain function of static settings (a search spec, a
dimension, a batch width) that returns the function to compile. :func:`compiled` lowers
and compiles it ahead of time for the arguments' shapes, with :func:`compiler_options`,
and keeps the executable under (the builder's qualified name, its settings, the
arguments' tree structure, shapes and dtypes): two programs share an entry only when they
are the same program for the same shapes, so a key can never return another program's
executable. Nothing else caches programs in memory (builders are not memoised, ``jax.jit``
is used only to lower). JAX's persistent cache (:mod:`jaxpallet._cache`) then keeps the
compiled code on disk between processes, keyed by the program's HLO.

The searches report compile time apart from run time (and the sweep the share of each),
which compiling explicitly makes exact: ``compile_s`` is 0 on a cache hit.
"""

from __future__ import annotations

import functools
import os
import time
from collections.abc import Callable, Hashable
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet._cache import OFF
from jaxpallet.records import Timing

_PROGRAMS: dict[tuple, Any] = {}

XLA_OPTIONS = {"xla_cpu_experimental_ynn_fusion_type": "LIBRARY_FUSION_TYPE_DOT"}
"""XLA options the searches compile with (where this jaxlib knows them): YNNPACK for
matrix products only.

By default XLA:CPU (JAX 0.10) also hands reductions to YNNPACK, with the elementwise
operations it can take along. The energy integral of a population is such a reduction,
and YNNPACK's fusion takes only its last few operations: every value the model computes
before them is then written to memory by a loop of its own and read back (1 191 bytes per
trajectory-sample at population 50, M = 8). Without it XLA fuses the model and the
integral into one loop (270 bytes per sample; the evaluator 3-4x faster), and adding
YNNPACK's elementwise fusions is as bad as its reductions. Measured by
experiments/bench/evaluator.py (``--xla-defaults``). A setting of the same option in ``XLA_FLAGS`` wins."""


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
    return treedef, tuple((np.shape(x), str(jnp.asarray(x).dtype)) for x in leaves)


def compiled(build: Callable[..., Callable], settings: tuple[Hashable, ...], *args: Any, rank_promotion: bool = False) -> tuple[Any, float]:
    """The executable of ``build(*settings)`` for ``args``, and the seconds spent
    compiling it now (0 when the cache held it).

    ``rank_promotion``: allow implicit rank promotion while tracing (evosax's own code
    relies on it; the package's tests make it an error)."""
    key = (build.__module__, build.__qualname__, settings, signature(args))
    executable = _PROGRAMS.get(key)
    if executable is not None:
        return executable, 0.0
    t0 = time.perf_counter()
    lowered = jax.jit(build(*settings))
    with jax.numpy_rank_promotion("allow" if rank_promotion else jax.config.jax_numpy_rank_promotion):
        executable = lowered.lower(*args).compile(compiler_options=compiler_options() or None)
    _PROGRAMS[key] = executable
    return executable, time.perf_counter() - t0


def run_timed(executable: Any, *args: Any) -> tuple[Any, float]:
    """Run an executable; the result as host arrays and the seconds it took."""
    t0 = time.perf_counter()
    out = jax.tree_util.tree_map(np.asarray, jax.block_until_ready(executable(*args)))
    return out, time.perf_counter() - t0


def run_program(
    build: Callable[..., Callable], settings: tuple[Hashable, ...], *args: Any, rank_promotion: bool = False
) -> tuple[Any, Timing]:
    """Compile (or fetch) and run a program: its result (host arrays) and its :class:`Timing`."""
    executable, compile_s = compiled(build, settings, *args, rank_promotion=rank_promotion)
    out, run_s = run_timed(executable, *args)
    return out, Timing(compile_s=compile_s, run_s=run_s)
