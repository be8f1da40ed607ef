"""Records of finished work, so that a rerun resumes: run records and sweep records.

- :class:`RunStore`: one JSON record and one ``.npz`` decision vector per finished run of
  an ``optimize`` job, in ``<output>/runs/<slug>.json`` and ``.npz``, each tagged with a
  fingerprint of everything that determined it.
- :class:`SweepStore`: one JSON line per finished order of a sweep, ``sweep.jsonl``,
  appended with one ``write`` and an ``fsync``; a torn last line (a kill mid-write) is
  dropped on reading.
- :func:`fingerprint`, :func:`result_fingerprint`: the one fingerprint policy. A
  *problem's* identity (a best-known table key, the robot an atlas was built for) is
  :func:`fingerprint` of its settings and model: it outlives software versions. A *stored
  result* (a run, a sweep order, an atlas node, a pallet move) is reused only under
  :func:`result_fingerprint`, which adds JAX's version, because a result is the output of
  compiled programs and another JAX may round differently: a rerun under another JAX
  computes anew instead of mixing results of two versions.
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from jaxpallet.errors import ConfigError, DataFileError
from jaxpallet.io.files import append_line, atomic_savez, atomic_write
from jaxpallet.io.record_json import run_from_json, run_to_json, sweep_from_json, sweep_to_json
from jaxpallet.records import RunRecord, SweepRecord


def fingerprint(content: Mapping[str, Any], model: Any) -> str:
    """A short hash of ``content`` (plain data) and the leaves of ``model`` (a pytree such
    as ``(robot, task)``): equal hashes mean equal settings."""
    import jax

    leaves = [np.asarray(x).tolist() for x in jax.tree_util.tree_leaves(model)]
    text = json.dumps({**content, "model": leaves}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def result_fingerprint(content: Mapping[str, Any], model: Any) -> str:
    """The fingerprint a stored result is reused under: :func:`fingerprint` of ``content``
    with JAX's version (the policy of the module docstring)."""
    import jax

    return fingerprint({**content, "jax": jax.__version__}, model)


def run_slug(name: str) -> str:
    """The file name of a run's records in ``<output>/runs/``: ``M0=8 cma`` -> ``M0_8_cma``."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "run"


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DataFileError(f"{path}: not a JSON record ({type(exc).__name__})") from None


class RunStore:
    """The finished runs of an ``optimize`` output folder (``<folder>/runs/``)."""

    def __init__(self, folder: Path):
        self.folder = Path(folder) / "runs"

    def paths(self, name: str) -> tuple[Path, Path]:
        slug = run_slug(name)
        return self.folder / f"{slug}.json", self.folder / f"{slug}.npz"

    def load(self, name: str, fp: str | None = None, with_z: bool = True) -> tuple[RunRecord, np.ndarray | None] | None:
        """(record, decision vector) of run ``name``, or None when it is not there, when its
        fingerprint is not ``fp`` (if given) or when its ``.npz`` is missing."""
        record_path, z_path = self.paths(name)
        if not record_path.exists():
            return None
        try:
            doc = _read_json(record_path)
        except DataFileError:
            return None  # a torn file cannot happen (atomic writes), but never trust one
        if not isinstance(doc, Mapping) or "record" not in doc or (fp is not None and doc.get("fingerprint") != fp):
            return None
        z = None
        if with_z:
            if not z_path.exists():
                return None
            z = np.load(z_path)["z"]
        return run_from_json(doc["record"]), z

    def save(self, name: str, fp: str, record: RunRecord, z: np.ndarray | None) -> None:
        """Write a run's decision vector (if any), then its record (the record last, so a
        record never points to a missing vector)."""
        record_path, z_path = self.paths(name)
        if z is not None:
            atomic_savez(z_path, z=np.asarray(z))
        atomic_write(record_path, json.dumps({"fingerprint": fp, "record": run_to_json(record)}, indent=1))

    def names(self) -> list[str]:
        """Names of the runs recorded here."""
        out = []
        for p in sorted(self.folder.glob("*.json")):
            doc = _read_json(p)
            if isinstance(doc, Mapping) and isinstance(doc.get("record"), Mapping) and "name" in doc["record"]:
                out.append(str(doc["record"]["name"]))
        return out


class SweepStore:
    """The per-order records of a sweep: a JSON-lines file, appended atomically.

    ``legacy``: the fingerprint the same settings had before JAX's version was part of it
    (sweeps written before this policy): a file written under it resumes, and its new lines keep it, so that
    one file holds one fingerprint."""

    def __init__(self, path: Path, fingerprint: str | None = None, legacy: str | None = None):
        self.path = Path(path)
        self.fingerprint = fingerprint
        self.legacy = legacy

    def load(self, repair: bool = True) -> dict[int, SweepRecord]:
        """Finished orders → record. A torn last line is dropped (and, with ``repair``,
        cut from the file); a record of another configuration is an error."""
        if not self.path.exists():
            return {}
        raw = self.path.read_bytes()
        records: dict[int, dict] = {}
        good = 0
        for line in raw.splitlines(keepends=True):
            if not line.endswith(b"\n"):
                break  # torn write: the process died mid-line
            try:
                rec = json.loads(line)
            except (UnicodeDecodeError, json.JSONDecodeError):
                raise DataFileError(f"{self.path}: line {len(records) + 1} is not a JSON record") from None
            if self.legacy and not records and rec.get("fingerprint") == self.legacy:
                self.fingerprint = self.legacy
            if self.fingerprint and rec.get("fingerprint") != self.fingerprint:
                raise ConfigError(
                    f"{self.path} holds a sweep of another configuration (fingerprint {rec.get('fingerprint')}, "
                    f"this one {self.fingerprint}; it covers the settings, the model and JAX's version): give another output_dir"
                )
            records[int(rec["M"])] = sweep_from_json(rec)
            good += len(line)
        if repair and good < len(raw):
            atomic_write(self.path, raw[:good])
        return records

    def append(self, record: SweepRecord) -> None:
        """One line, one ``write`` call, then ``fsync``: a reader sees all of it or none."""
        append_line(self.path, (json.dumps(sweep_to_json(record), separators=(",", ":")) + "\n").encode())
