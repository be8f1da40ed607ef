"""The typed records (:mod:`jaxpallet.records`) as JSON, and back.

Every record's JSON is derived from its dataclass fields (:func:`to_json`,
:func:`from_json`): a field is written under its name, or the key its metadata names
(:func:`~jaxpallet.records.json_field`: ``Gap.best_known_J`` as ``energy_J``, a run's
``gap`` as ``best_known``, its search info's keys in the run's own object), its value by
its type (a nested record as an object, a tuple as a list, an enum by its key, a
:class:`~jaxpallet.records.Verdict` by its text); an optional field that is unset is left
out. Reading goes by the field's type hint, a key an early file lacks taking the field's
default or its ``legacy`` value. Three records have a layout of their own (:data:`CODECS`):
:class:`~jaxpallet.records.Energy` (per joint and summed), the drive's accounting, and the
feasibility (with its worst limit beside the checks); a sweep order (one sweep.jsonl line)
holds a subset of its run's keys beside its own fields, its decision vector packed.

The JSON layout is the one results.json, sweep.jsonl and ``runs/<name>.json`` have always
had (new keys are added, none is dropped or renamed), so output folders written by any
earlier version still load and resume: a key an earlier version did not write reads as
None (the caller then recomputes what it needs, e.g. the feasibility of a record from
before the limits existed).

- :func:`run_to_json`, :func:`run_from_json`: one run (results.json's ``trajectories``);
- :func:`sweep_to_json`, :func:`sweep_from_json`: one order of a sweep (a sweep.jsonl line);
- :func:`results_document`: the whole results.json of an output folder.
"""

from __future__ import annotations

import base64
import dataclasses
import datetime as _dt
import enum
import types
import typing
from collections.abc import Mapping
from typing import Any

import numpy as np

from jaxpallet._version import __version__
from jaxpallet.errors import DataFileError
from jaxpallet.records import (
    DRIVE_FIELDS,
    ENERGY_FIELDS,
    FLAT,
    DriveEnergy,
    Energy,
    Fallback,
    Feasibility,
    LimitCheck,
    RunRecord,
    SearchInfo,
    StopReason,
    SweepRecord,
    Verdict,
)

# ----------------------------------------------------------------------------- the derivation


def to_json(record: Any, skip: tuple[str, ...] = ()) -> dict[str, Any]:
    """A record's JSON object from its fields (those in ``skip`` aside), as the module
    docstring says."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(record):
        value = getattr(record, f.name)
        if f.name in skip or (value is None and f.default is None):
            continue
        data = value_to_json(value)
        key = f.metadata.get("json", f.name)
        if key == FLAT:
            out.update(data)
        else:
            out[key] = data
    return out


def value_to_json(value: Any) -> Any:
    """One value as JSON: by :data:`CODECS`, a record's fields, an enum's key (a
    :class:`~jaxpallet.records.Verdict`'s text), lists for tuples and arrays."""
    codec = CODECS.get(type(value))
    if codec is not None:
        return codec[0](value)
    if dataclasses.is_dataclass(value):
        return to_json(value)
    if isinstance(value, Verdict):
        return value.value
    if isinstance(value, enum.Enum):
        return value.name
    if isinstance(value, tuple | list):
        return [value_to_json(v) for v in value]
    if isinstance(value, Mapping):
        return {k: value_to_json(v) for k, v in value.items()}
    if isinstance(value, np.ndarray | np.generic):
        return value.tolist()
    return value


def from_json(cls: type, d: Mapping[str, Any]) -> Any:
    """A record of type ``cls`` from its JSON object (this version's or an earlier one's:
    a missing key takes the field's default, or its ``legacy`` value)."""
    hints = typing.get_type_hints(cls)
    values = {}
    for f in dataclasses.fields(cls):
        key = f.metadata.get("json", f.name)
        raw = d if key == FLAT else d.get(key)
        if raw is None:
            if "legacy" in f.metadata:
                values[f.name] = f.metadata["legacy"]
            elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                values[f.name] = None  # (a required field an early file lacks or left empty)
            continue
        values[f.name] = value_from_json(raw, hints[f.name])
    return cls(**values)


def value_from_json(raw: Any, hint: Any) -> Any:
    """One value of type ``hint`` from JSON (the inverse of :func:`value_to_json`)."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        kinds = [a for a in args if a is not type(None)]
        if raw is None:
            return None
        return raw if len(kinds) > 1 else value_from_json(raw, kinds[0])  # (int | str: as written)
    if hint in CODECS:
        return CODECS[hint][1](raw)
    if dataclasses.is_dataclass(hint):
        return from_json(hint, raw)
    if isinstance(hint, type) and issubclass(hint, Verdict):
        return Verdict(raw)
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        return hint[raw]
    if origin is tuple:
        return tuple(value_from_json(v, args[0] if args else Any) for v in raw)
    if origin in (Mapping, dict) and args and args[1] is not Any:
        return {k: value_from_json(v, args[1]) for k, v in raw.items()}
    if hint is np.ndarray:
        return np.asarray(raw, dtype=float)
    if hint in (int, float, str, bool):
        return hint(raw)
    return dict(raw) if isinstance(raw, Mapping) else raw


# ----------------------------------------------------------------------------- records of their own layout


def energy_to_json(e: Energy) -> dict[str, Any]:
    """``{"per_joint": {field: [w, s, e]}, "sum": {field: total}}``, J."""
    per_joint = {k: [float(v) for v in np.asarray(getattr(e, k))] for k in ENERGY_FIELDS}
    return {"per_joint": per_joint, "sum": {k: float(np.sum(v)) for k, v in per_joint.items()}}


def energy_from_json(d: Mapping[str, Any]) -> Energy:
    return Energy(**{k: np.asarray(d["per_joint"][k], dtype=float) for k in ENERGY_FIELDS})


def drive_to_json(d: DriveEnergy) -> dict[str, float]:
    return {**{k: float(getattr(d, k)) for k in DRIVE_FIELDS}, "efficiency": float(d.efficiency)}


def drive_from_json(d: Mapping[str, Any]) -> DriveEnergy:
    return DriveEnergy(**{k: np.asarray(float(d[k])) for k in DRIVE_FIELDS}, efficiency=np.asarray(float(d.get("efficiency", 0.9))))


def feasibility_to_json(f: Feasibility) -> dict[str, Any]:
    """The ``limits`` block: its fields (per limit {peak, bound, ratio, unit, enforced}),
    with the worst limit, whether it is feasible and the reducer ratio beside them."""
    worst = f.worst
    derived = {"feasible": f.feasible, "worst": {"limit": worst.limit, "joint": worst.joint, "ratio": worst.ratio}}
    return {**derived, **to_json(f, skip=("limits",)), "reducer_ratio": f.reducer_ratio, "limits": value_to_json(dict(f.limits))}


def feasibility_from_json(d: Mapping[str, Any]) -> Feasibility | None:
    if not isinstance(d, Mapping) or "limits" not in d:
        return None  # (a record of a version before the limits)
    checks = {k: from_json(LimitCheck, c) for k, c in d["limits"].items()}
    return dataclasses.replace(from_json(Feasibility, {**d, "limits": {}}), limits=checks, spec=d.get("spec") or {})


def pack(z: np.ndarray) -> str:
    """A (3, k) decision vector as base64 of little-endian float64."""
    return base64.b64encode(np.asarray(z, dtype="<f8").tobytes()).decode()


def unpack(text: str) -> np.ndarray:
    """(3, k) from :func:`pack`."""
    return np.frombuffer(base64.b64decode(text), dtype="<f8").reshape(3, -1).copy()


CODECS: dict[type, tuple[Any, Any]] = {
    Energy: (energy_to_json, energy_from_json),
    DriveEnergy: (drive_to_json, drive_from_json),
    Feasibility: (feasibility_to_json, feasibility_from_json),
    np.ndarray: (pack, unpack),
}
"""The types with a JSON layout of their own: (to JSON, from JSON)."""


# ----------------------------------------------------------------------------- runs


def _stop_from_text(text: str | None) -> tuple[StopReason, Fallback]:
    """The stop reason and fallback of results.json's ``stop_reason`` text (all that
    files of jaxpallet 0.1 say of them)."""
    if not text:
        return StopReason.EVALUATED, Fallback.NONE
    head = text.split(";")[0].strip()
    stop = StopReason(head) if head in {s.value for s in StopReason} else StopReason.EVALUATED
    fallback = Fallback.START if "the start, within the limits, is reported" in text else Fallback.NONE
    return stop, Fallback.INFEASIBLE if "infeasible:" in text else fallback


def run_to_json(r: RunRecord) -> dict[str, Any]:
    """One run as results.json's ``trajectories`` hold it: its fields, with whether it is
    feasible beside them and the stop reason in words beside the search's keys (a
    polynomial run: one evaluation)."""
    out = to_json(r)
    if r.limits is not None:
        out["feasible"] = r.limits.feasible
    if r.search_info is None:
        out["evaluations"] = 1
    else:
        out["stop_reason"] = r.search_info.stop_text(r.limits)
    return out


def run_from_json(d: Mapping[str, Any]) -> RunRecord:
    """A run record written by this or an earlier version (keys it lacks read as None, or
    as the field's legacy value)."""
    search = d.get("search")
    d = {**d, "search": search if isinstance(search, Mapping) or not search else {"name": search}}
    run = from_json(RunRecord, {**d, "limits": None})
    return dataclasses.replace(run, limits=feasibility_from_json(d.get("limits")), search_info=search_info_from_json(d))


def search_info_from_json(d: Mapping[str, Any]) -> SearchInfo | None:
    """The search info of a run record of this or an earlier version (which stored the
    stop reason and fallback only in words; a polynomial run has none)."""
    if "stop_reason" not in d and "refine_stage_energy" not in d and "history" not in d:
        return None
    stop, fallback = _stop_from_text(d.get("stop_reason"))
    info = from_json(SearchInfo, {**d, "stop": d.get("stop") or stop.name, "fallback": d.get("fallback") or fallback.name})
    return dataclasses.replace(info, served=info.served or None)  # ("" before the verdict was typed)


# ----------------------------------------------------------------------------- sweeps


SWEEP_RUN_KEYS = (
    "energy",
    "drive",
    "jerk",
    "boundary_error",
    "boundary_jerk",
    "limits",
    "feasible",
    "quadrature_change_at_2N",
    "best_known",
)
"""The keys a sweep.jsonl line shares with a run record."""


def sweep_to_json(s: SweepRecord) -> dict[str, Any]:
    """One order of a sweep as a sweep.jsonl line: its run's order, grid, search name and
    seed, the run's :data:`SWEEP_RUN_KEYS`, the search's evaluations, then the order's own
    fields (its decision vector packed)."""
    r, info = s.run, s.run.search_info or SearchInfo()
    run = run_to_json(r)
    head = {"M": r.M, "samples": r.samples, "search": (r.search or {}).get("name", ""), "seed": r.seed}
    shared = {k: run[k] for k in SWEEP_RUN_KEYS if k in run}
    counts = {"evaluations": info.evaluations, "generations": info.generations, "time": run["time"]}
    return {**head, **shared, **counts, **to_json(s, skip=("run",))}


def sweep_from_json(d: Mapping[str, Any]) -> SweepRecord:
    """A sweep.jsonl line (of this or an earlier version)."""
    if "z" not in d or "M" not in d:
        raise DataFileError(f"a sweep record needs M and z (it has {', '.join(sorted(d)) or 'nothing'})")
    run = run_from_json({**d, "name": f"M = {d['M']}", "law": "fourier", "search": {"name": d.get("search", "")}})
    info = SearchInfo(
        strategy=str(d.get("strategy", "")), evaluations=int(d.get("evaluations", 0)), generations=int(d.get("generations", 0))
    )
    defaults = {
        "bucket": d["M"],
        "report_samples": d.get("samples", 0),
        "sweep_warm_starts": d.get("warm_start", False),
        "search_energy": d["energy"]["sum"]["total"],
    }
    record = from_json(SweepRecord, {**defaults, **{k: v for k, v in d.items() if v is not None}, "run": None})
    return dataclasses.replace(record, run=dataclasses.replace(run, search_info=info))


# ----------------------------------------------------------------------------- results.json


def results_document(
    robot_name: str,
    task: Mapping[str, Any],
    robot_parameters: Mapping[str, Any],
    records: list[RunRecord],
    baseline: str = "3-4-5",
    accounting: str = "paper",
    config: Any = None,
) -> dict[str, Any]:
    """The results.json document of an output folder: version, date, robot, task (as
    plain data), the robot's parameters, the baseline and accounting of the reductions,
    every run, and the composed config."""
    return {
        "jaxpallet_version": __version__,
        "created": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "robot": robot_name,
        "task": dict(task),
        "robot_parameters": dict(robot_parameters),
        "baseline": baseline,
        "accounting": accounting,
        "trajectories": [run_to_json(r) for r in records],
        "config": config,
    }
