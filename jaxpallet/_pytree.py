"""Frozen dataclasses registered as JAX pytrees.

Numeric fields are leaves (so `jax.grad` can differentiate through robot and task
parameters); fields declared with ``static=True`` are metadata and take part in the
jit cache key instead.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import jax


def pytree_dataclass(cls: type) -> type:
    """Make ``cls`` a frozen dataclass and register it with ``jax.tree_util``."""
    cls = dataclasses.dataclass(frozen=True)(cls)
    return jax.tree_util.register_dataclass(cls)


def field(*, static: bool = False, rule: str | None = None, unit: str = "", **kwargs: Any):
    """A dataclass field with metadata.

    Args:
      static: a pytree metadata field instead of a leaf.
      rule: the validation rule for numeric leaves: ``"positive"`` (> 0),
        ``"nonnegative"`` (>= 0), ``"sign"`` (each element -1, 0 or +1) or ``None`` (finite).
      unit: the SI unit, used in error messages.
    """
    metadata = {"static": static, "rule": rule, "unit": unit}
    return dataclasses.field(metadata=metadata, **kwargs)
