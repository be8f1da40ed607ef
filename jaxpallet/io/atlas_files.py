"""The atlas's files: the atlas itself (one ``.npz``) and the nodes of a build in progress
(one ``.npz`` per node in a folder, so that an interrupted build resumes).

An atlas file holds the arrays ``z`` (nodes, basins, dim), ``energy`` and ``feasible``
(nodes, basins) and ``meta``, a JSON header with ``kind: "jaxpallet atlas"`` (the region,
order, limits, robot and build time it was made with); a file written before atlases kept
several basins per node holds ``z`` (nodes, dim) and reads back as one basin. A node file
holds one node's answers, its index, the build's key and the seconds it took.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from jaxpallet.errors import ConfigError, DataFileError
from jaxpallet.io.files import atomic_savez

KIND = "jaxpallet atlas"


def write_atlas(path: Path, z: np.ndarray, energy: np.ndarray, feasible: np.ndarray, meta: dict[str, Any]) -> Path:
    """Write an atlas file (``meta`` gets its ``kind``)."""
    header = {"kind": KIND, **meta}
    return atomic_savez(
        Path(path), z=np.asarray(z), energy=np.asarray(energy), feasible=np.asarray(feasible), meta=np.asarray(json.dumps(header))
    )


def read_atlas(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
    """(z (nodes, basins, dim), energy, feasible (nodes, basins), meta) of an atlas file.

    Raises:
      DataFileError: the file is missing, not an ``.npz``, or not an atlas (one line)."""
    path = Path(path)
    if not path.is_file():
        raise DataFileError(f"{path}: no such atlas file")
    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError, zipfile.BadZipFile):
        raise DataFileError(f"{path}: not a jaxpallet atlas (not an .npz file)") from None
    try:
        with data:
            meta = json.loads(str(data["meta"]))
            z, energy, feasible = np.asarray(data["z"], float), np.asarray(data["energy"], float), np.asarray(data["feasible"], bool)
    except (KeyError, ValueError, json.JSONDecodeError):
        raise DataFileError(f"{path}: not a jaxpallet atlas (no atlas header)") from None
    if not isinstance(meta, dict) or meta.get("kind") != KIND:
        raise DataFileError(f"{path}: not a jaxpallet atlas (no atlas header)")
    if z.ndim == 2:  # written before atlases kept several basins per node
        z, energy, feasible = z[:, None, :], energy[:, None], feasible[:, None]
    if z.ndim != 3 or energy.shape != z.shape[:2] or feasible.shape != z.shape[:2]:
        raise DataFileError(f"{path}: a corrupt atlas (arrays of shapes {z.shape}, {energy.shape}, {feasible.shape})")
    return z, energy, feasible, meta


class NodeStore:
    """The nodes an atlas build has solved so far, one ``.npz`` per node in a folder, so
    that an interrupted build resumes where it stopped; tagged with a fingerprint of the
    build's settings (a folder of another build is refused). A node is its answers
    (basins, dim), their energies and feasibility (basins,); a node file written before
    nodes kept several basins reads back as one."""

    def __init__(self, folder: Path, key: str):
        self.folder, self.key = Path(folder), key

    def path(self, i: int) -> Path:
        return self.folder / f"node_{i:05d}.npz"

    @staticmethod
    def _node(d: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        z, energy, feasible = (
            np.asarray(d["z"], float),
            np.atleast_1d(np.asarray(d["energy"], float)),
            np.atleast_1d(np.asarray(d["feasible"], bool)),
        )
        return (z if z.ndim == 2 else z[None]), energy, feasible

    def load(self) -> tuple[dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]], float]:
        """The solved nodes by index, (z, energy, feasible) each, and the seconds spent
        solving them (nodes saved before 0.2.0 did not record theirs)."""
        out, seconds = {}, 0.0
        for path in sorted(self.folder.glob("node_*.npz")):
            with np.load(path, allow_pickle=False) as d:
                if str(d["key"]) != self.key:
                    raise ConfigError(f"{self.folder} holds the nodes of another atlas build: give another output folder")
                out[int(d["index"])] = self._node(d)
                seconds += float(d["seconds"]) if "seconds" in d.files else 0.0
        return out, seconds

    def read(self, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """Node ``i`` if it is in the folder (another process of the same build may have
        solved it since :meth:`load`), else None."""
        path = self.path(i)
        if not path.exists():
            return None
        with np.load(path, allow_pickle=False) as d:
            return self._node(d)

    def save(self, i: int, z: np.ndarray, energy: np.ndarray, feasible: np.ndarray, seconds: float = 0.0) -> None:
        atomic_savez(
            self.path(i),
            index=i,
            z=np.asarray(z),
            energy=np.asarray(energy),
            feasible=np.asarray(feasible),
            key=np.asarray(self.key),
            seconds=seconds,
        )


__all__ = ["KIND", "NodeStore", "read_atlas", "write_atlas"]
