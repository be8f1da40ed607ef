"""Writing files so that an interrupted program never leaves half of one.

:func:`atomic_write` is the one writer: every file a job writes (JSON, Markdown, CSV,
YAML, NPZ, PNG) goes through it (write a temporary file in the same folder, fsync,
rename). :func:`append_line` appends one record to a JSON-lines file with a single
``write`` and an ``fsync``, so a reader sees all of the line or none of it.
"""

from __future__ import annotations

import io
import os
import tempfile
from pathlib import Path

import numpy as np


def atomic_write(path: Path, data: str | bytes) -> Path:
    """Write ``data`` (text is UTF-8) so that a reader never sees half of it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = data.encode("utf-8") if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(payload)
            fh.flush()
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the usual mode
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_savez(path: Path, **arrays: np.ndarray) -> Path:
    """``numpy.savez`` through :func:`atomic_write`."""
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return atomic_write(path, buf.getvalue())


def append_line(path: Path, line: bytes) -> None:
    """Append one newline-terminated line with a single ``write``, then ``fsync``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line)
        os.fsync(fd)
    finally:
        os.close(fd)
