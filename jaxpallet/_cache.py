"""JAX's persistent compilation cache: compiled programs kept on disk between processes.

On by default (importing jaxpallet turns it on), in ``$JAXPALLET_CACHE`` or else
``$XDG_CACHE_HOME/jaxpallet/xla`` (``~/.cache/jaxpallet/xla``). ``JAXPALLET_CACHE=off``
turns it off for a process; the root config's ``compilation_cache: false`` does so for a
job; :func:`set_compilation_cache` from Python. A second ``make run`` then spends a small
fraction of its first run's compile time compiling (it loads the programs instead).
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

import jax
from jax.experimental.compilation_cache import compilation_cache as _jax_cache

OFF = ("off", "0", "false", "no", "none")
logging.getLogger("jax._src.compilation_cache").setLevel(logging.WARNING)  # not a line per reset under Hydra's INFO logging


def default_cache_dir() -> Path | None:
    """Where the cache lives: ``$JAXPALLET_CACHE`` (None when it says off), else
    ``$XDG_CACHE_HOME/jaxpallet/xla``, else ``~/.cache/jaxpallet/xla``."""
    env = os.environ.get("JAXPALLET_CACHE")
    if env is not None:
        return None if env.strip().lower() in OFF else Path(env).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "jaxpallet" / "xla"


def set_compilation_cache(path: str | Path | None) -> Path | None:
    """Keep compiled programs in ``path`` (created if need be), or turn the cache off
    (None). Every program is cached, however quickly it compiled. Returns the folder.
    May be called again at any time: JAX re-reads the settings on its next compile."""
    _jax_cache.reset_cache()  # JAX decides once whether to use the cache; make it decide again
    if path is None:
        jax.config.update("jax_enable_compilation_cache", False)
        return None
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        jax.config.update("jax_enable_compilation_cache", False)  # a read-only home: no cache, no error
        return None
    jax.config.update("jax_enable_compilation_cache", True)
    jax.config.update("jax_compilation_cache_dir", str(path))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    return path


def compilation_cache_dir() -> Path | None:
    """The folder in use, or None when the cache is off."""
    if not jax.config.jax_enable_compilation_cache or not jax.config.jax_compilation_cache_dir:
        return None
    return Path(jax.config.jax_compilation_cache_dir)
