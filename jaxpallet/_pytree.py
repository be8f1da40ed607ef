"""Frozen dataclasses registered as JAX pytrees, with ``.replace`` (as flax.struct).

Numeric fields are leaves (so ``jax.grad`` can differentiate through robot and task
parameters, and compiled loops can carry them); fields declared with
``spec.field(static=True)`` are metadata and take part in the jit cache key instead.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import jax


def _replace(self: Any, **changes: Any) -> Any:
    """A copy with fields replaced."""
    return dataclasses.replace(self, **changes)


def pytree_dataclass(cls: type) -> type:
    """Make ``cls`` a frozen dataclass with ``.replace`` and register it with ``jax.tree_util``."""
    cls = dataclasses.dataclass(frozen=True)(cls)
    if "replace" not in cls.__dict__:
        cls.replace = _replace
    return jax.tree_util.register_dataclass(cls)


def array_module(*trees: Any) -> Any:
    """``numpy`` when every leaf of ``trees`` is a concrete value, else ``jax.numpy``: set-up
    code (a grid, a basis, a problem's bounds) computes on the host, where each JAX
    operation on concrete values would compile a program of its own, and traces as usual
    inside ``jit``."""
    import jax.numpy as jnp
    import numpy as np

    traced = any(isinstance(leaf, jax.core.Tracer) for leaf in jax.tree_util.tree_leaves(trees))
    return jnp if traced else np
