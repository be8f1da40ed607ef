"""How a population is spread over devices and cut into chunks when its energy is evaluated."""

from __future__ import annotations

import dataclasses

import jax
import numpy as np
from jax.sharding import Mesh

from jaxpallet.errors import ConfigError

CHUNK_SAMPLES = 50_000
"""Trajectory-samples per chunk for ``chunk_size="auto"`` (about a megabyte of each
intermediate: measured best on a 2-core CPU, experiments/bench/run_all.py)."""


@dataclasses.dataclass(frozen=True)
class PopulationLayout:
    """How a population is spread and cut when its energy is evaluated.

    Attributes:
      mesh: a 1-D device mesh (axis ``population``): individuals are sharded over its
        devices with ``jax.sharding`` (None: one device). Results equal one device's.
      chunk_size: evaluate at most this many individuals at once (``lax.map`` over
        chunks, each vmapped); ``"auto"`` (the default) picks about
        :data:`CHUNK_SAMPLES` trajectory-samples per chunk; None: all at once. Chunks
        bound memory and keep intermediates in cache: at population 1000, M = 8 the
        energy takes 157 ms in chunks of 50 against 392 ms all at once (2-core CPU).
        With a mesh, "auto" means no chunking (each device takes its share at once).
    """

    mesh: Mesh | None = None
    chunk_size: int | str | None = "auto"

    def chunk_for(self, population: int, samples: int) -> int | None:
        """Individuals per chunk for a population on a grid, or None for all at once."""
        chunk = self.chunk_size
        if chunk == "auto":
            chunk = None if self.mesh is not None else max(1, CHUNK_SAMPLES // samples)
        return chunk if chunk is not None and chunk < population else None


DEFAULT_LAYOUT = PopulationLayout()


def make_layout(devices: int | str | None = 1, chunk_size: int | str | None = "auto") -> PopulationLayout:
    """A :class:`PopulationLayout` from config values: ``devices`` is 1, ``all`` or a count;
    ``chunk_size`` a count, ``auto`` or None (no chunking)."""
    available = jax.devices()
    if devices in (None, 1, "1"):
        mesh = None
    else:
        n = len(available) if devices == "all" else devices
        if not isinstance(n, int) or not 1 <= n <= len(available):
            raise ConfigError(f"evaluator.devices = {devices!r} must be 1, 'all' or a count up to the {len(available)} device(s) here")
        mesh = Mesh(np.array(available[:n]), ("population",)) if n > 1 else None
    if chunk_size not in (None, "auto") and (not isinstance(chunk_size, int) or chunk_size < 1):
        raise ConfigError(f"evaluator.chunk_size = {chunk_size!r} must be a whole number >= 1, auto or null")
    return PopulationLayout(mesh=mesh, chunk_size=chunk_size)
