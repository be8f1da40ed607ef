"""results.json, the summary file of an ``optimize`` output folder: written atomically,
read back with a one-line error for anything that is not one (the document itself is
:func:`jaxpallet.io.record_json.results_document`)."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from jaxpallet.errors import DataFileError
from jaxpallet.io.files import atomic_write

NAME = "results.json"


def write_results_file(folder: Path, doc: Mapping[str, Any]) -> Path:
    """Write a results document as ``folder/results.json``."""
    return atomic_write(Path(folder) / NAME, json.dumps(doc, indent=1, default=float))


def read_results_file(folder: Path) -> dict[str, Any]:
    """The results document of an ``optimize`` output folder.

    Raises:
      DataFileError: there is none, or it is not JSON, or not a jaxpallet results file."""
    path = Path(folder) / NAME
    if not path.is_file():
        raise DataFileError(f"{folder}: not an optimize output folder (no results.json)")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise DataFileError(f"{path}: not a results.json of jaxpallet (not JSON)") from None
    if not isinstance(doc, Mapping) or "task" not in doc or "trajectories" not in doc:
        raise DataFileError(f"{path}: not a results.json of jaxpallet (no task or trajectories)")
    return dict(doc)


__all__ = ["NAME", "read_results_file", "write_results_file"]
