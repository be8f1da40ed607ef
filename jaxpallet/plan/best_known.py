"""The best-known energies: the lowest energy anything here has found for a problem, with
the decision vector that reaches it, so that every search reports how far it is from
the minimum.

A *problem* is a task, the limits a search enforces, the objective it minimises, the
order M and the grid (samples): :func:`problem_key` hashes them with the robot's
parameters. ``jaxpallet/best_known.csv`` (one row per problem: task, limits, M,
samples, energy, how it was found, date, key, vector file) holds the entries; each
entry's vector is ``jaxpallet/best_known/<key>.npz``, so the energy can be
checked by re-evaluating it (the tests do, to 1e-9). :func:`propose` lowers an entry
whenever a search finds better (benchmarks and long-effort runs call it).

The table and its vectors ship in the wheel; ``JAXPALLET_BEST_KNOWN=<csv>`` reads another
table (its vectors beside it).
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import datetime as _dt
import fcntl
import functools
import io
import os
from pathlib import Path

import numpy as np

from jaxpallet.errors import DataFileError
from jaxpallet.io.files import atomic_savez, atomic_write
from jaxpallet.io.stores import fingerprint
from jaxpallet.model.limits import DEFAULT, NONE, LimitsSpec
from jaxpallet.model.robot import Robot
from jaxpallet.model.task import Task
from jaxpallet.plan.runs import RunPlan
from jaxpallet.records import Gap, RunRecord

COLUMNS = ("task", "limits", "M", "samples", "energy_J", "method", "date", "key", "vector")
PACKAGED = Path(__file__).resolve().parents[1] / "best_known.csv"
"""The table in the package, ``jaxpallet/best_known.csv``."""


@dataclasses.dataclass(frozen=True)
class Entry:
    """One row of the best-known table: the problem (task name, limits label, M, samples,
    its :func:`problem_key`), the lowest energy found (J), how and when, and the file of
    its decision vector (relative to the table's folder)."""

    task: str
    limits: str
    M: int
    samples: int
    energy_J: float
    method: str
    date: str
    key: str
    vector: str


def table_path() -> Path:
    """The best-known table in use: ``$JAXPALLET_BEST_KNOWN``, else the packaged one."""
    return Path(os.environ.get("JAXPALLET_BEST_KNOWN") or PACKAGED)


def limits_label(spec: LimitsSpec) -> str:
    """``none`` (nothing enforced), ``default`` (the robot's speed and torque limits) or
    ``custom``."""
    return "none" if spec == NONE else "default" if spec == DEFAULT else "custom"


def problem_key(robot: Robot, task: Task, M: int, samples: int, limits: LimitsSpec, objective: str = "paper") -> str:
    """A hash of everything that fixes a problem's minimum: the robot's parameters, the
    task, the enforced limits, the objective, the order and the grid."""
    content = {"M": int(M), "samples": int(samples), "limits": dataclasses.asdict(limits), "objective": objective, "what": "best_known"}
    return fingerprint(content, (robot, task))


def plan_key(plan: RunPlan, robot: Robot, task: Task) -> str:
    """The :func:`problem_key` of a Fourier run's plan."""
    return problem_key(robot, task, plan.M, plan.samples, plan.limits, plan.energy.minimised)


def read_table(path: Path | None = None) -> dict[str, Entry]:
    """The entries of a best-known table by key ({} when there is no table)."""
    path = table_path() if path is None else Path(path)
    if not path.is_file():
        return {}
    return dict(_read_table(path, path.stat().st_mtime_ns))


@functools.lru_cache(maxsize=4)
def _read_table(path: Path, mtime_ns: int) -> dict[str, Entry]:  # read again when the file changes
    try:
        rows = list(csv.DictReader(io.StringIO(path.read_text(encoding="utf-8"))))
        entries = [Entry(**{**row, "M": int(row["M"]), "samples": int(row["samples"]), "energy_J": float(row["energy_J"])}) for row in rows]
    except (KeyError, TypeError, ValueError, UnicodeDecodeError) as exc:
        raise DataFileError(f"{path}: not a best-known table ({type(exc).__name__}: {exc})") from None
    return {e.key: e for e in entries}


def write_table(entries: dict[str, Entry], path: Path | None = None) -> Path:
    """Write a best-known table, rows ordered by task, limits and M."""
    path = table_path() if path is None else Path(path)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for e in sorted(entries.values(), key=lambda e: (e.task, e.limits, e.M, e.samples)):
        w.writerow([e.task, e.limits, e.M, e.samples, f"{e.energy_J:.9f}", e.method, e.date, e.key, e.vector])
    return atomic_write(path, buf.getvalue())


def vector(entry: Entry, path: Path | None = None) -> np.ndarray:
    """The decision vector of an entry (flat, the family of order M exactly)."""
    folder = (table_path() if path is None else Path(path)).parent
    return np.load(folder / entry.vector)["z"]


def gap(energy: float, entry: Entry) -> Gap:
    """An energy against an entry: the entry's energy and the gap, %."""
    return Gap(best_known_J=entry.energy_J, gap_pct=100.0 * (energy / entry.energy_J - 1.0), method=entry.method)


def with_gap(record: RunRecord, robot: Robot, task: Task, plan: RunPlan, samples: int | None = None) -> RunRecord:
    """The record with its gap to the best-known energy of the same problem (on the grid of
    ``samples``; None: the plan's), where the table holds one (a Fourier run, within the
    limits where its search enforced any: with none enforced, every answer counts)."""
    if plan.polynomial or (not record.feasible and plan.limits != NONE):
        return record
    key = problem_key(robot, task, plan.M, samples or plan.samples, plan.limits, plan.energy.minimised)
    entry = read_table().get(key)
    return record if entry is None else dataclasses.replace(record, gap=gap(record.total, entry))


GAIN = 1e-9
"""An offer replaces an entry only when it is lower by more than this (relative): the same
motion found again, embedded into a higher order or read back on another machine, differs
from the entry by rounding alone, and the table keeps who found it first."""


def propose(
    robot: Robot,
    task: Task,
    M: int,
    samples: int,
    limits: LimitsSpec,
    energy: float,
    z: np.ndarray,
    method: str,
    objective: str = "paper",
    path: Path | None = None,
) -> bool:
    """Offer a result (energy J on that problem's grid, within the limits, and its flat
    decision vector of order M) to the table: it becomes the entry when it is lower than
    the entry (by more than :data:`GAIN`) or the table has none. Returns whether it did. Processes that propose at the
    same time take turns (a lock file beside the table), so none loses another's entry."""
    path = table_path() if path is None else Path(path)
    key = problem_key(robot, task, M, samples, limits, objective)
    with _locked(path):
        entries = dict(read_table(path))
        old = entries.get(key)
        if old is not None and energy >= old.energy_J * (1.0 - GAIN):
            return False
        file = f"best_known/{task.name}_{limits_label(limits)}_M{M}_N{samples}_{key[:8]}.npz"
        atomic_savez(path.parent / file, z=np.asarray(z, dtype=float))
        date = _dt.date.today().isoformat()
        entries[key] = Entry(task.name, limits_label(limits), int(M), int(samples), float(energy), method, date, key, file)
        write_table(entries, path)
    return True


@contextlib.contextmanager
def _locked(path: Path):
    """An exclusive lock on ``<table>.lock`` while the block runs."""
    with open(path.with_suffix(path.suffix + ".lock"), "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)
