"""Ahead-of-time compilation, cached per program and argument shapes.

``jax.jit`` caches too, but hides whether a call compiled. The searches report compile
time apart from run time (and the sweep the share of each), so they lower and compile
explicitly and keep the executables here.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Hashable
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

_EXECUTABLES: dict[tuple, Any] = {}


def signature(tree: Any) -> tuple:
    """Tree structure (static fields included) and leaf shapes and dtypes."""
    leaves, treedef = jax.tree_util.tree_flatten(tree)
    return treedef, tuple((np.shape(x), str(jnp.asarray(x).dtype)) for x in leaves)


def compiled(key: Hashable, fn: Callable, *args: Any, allow_rank_promotion: bool = False) -> tuple[Any, float]:
    """The executable of jitted ``fn`` for ``args``, and the seconds spent compiling it
    now (0 when it was cached under ``key`` and these shapes)."""
    cache_key = (key, signature(args))
    executable = _EXECUTABLES.get(cache_key)
    if executable is not None:
        return executable, 0.0
    t0 = time.perf_counter()
    if allow_rank_promotion:  # evosax's own code relies on implicit rank promotion
        with jax.numpy_rank_promotion("allow"):
            executable = fn.lower(*args).compile()
    else:
        executable = fn.lower(*args).compile()
    _EXECUTABLES[cache_key] = executable
    return executable, time.perf_counter() - t0


def run_timed(executable: Any, *args: Any) -> tuple[Any, float]:
    """Run an executable; the result as host arrays and the seconds it took."""
    t0 = time.perf_counter()
    out = jax.tree_util.tree_map(np.asarray, jax.block_until_ready(executable(*args)))
    return out, time.perf_counter() - t0
