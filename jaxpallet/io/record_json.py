"""The typed records (:mod:`jaxpallet.records`) as JSON, and back.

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
from collections.abc import Mapping
from typing import Any

import numpy as np

from jaxpallet._version import __version__
from jaxpallet.records import (
    DRIVE_FIELDS,
    ENERGY_FIELDS,
    DriveEnergy,
    Energy,
    Fallback,
    Feasibility,
    Gap,
    JerkSummary,
    LimitCheck,
    Reduction,
    RunRecord,
    SearchInfo,
    StopReason,
    SweepRecord,
    Timing,
    Verdict,
)

# ----------------------------------------------------------------------------- parts


def energy_to_json(e: Energy) -> dict[str, Any]:
    """``{"per_joint": {field: [w, s, e]}, "sum": {field: total}}``, J."""
    per_joint = {k: [float(v) for v in np.asarray(getattr(e, k))] for k in ENERGY_FIELDS}
    return {"per_joint": per_joint, "sum": {k: float(np.sum(v)) for k, v in per_joint.items()}}


def energy_from_json(d: Mapping[str, Any]) -> Energy:
    return Energy(**{k: np.asarray(d["per_joint"][k], dtype=float) for k in ENERGY_FIELDS})


def drive_to_json(d: DriveEnergy) -> dict[str, float]:
    return {**{k: float(getattr(d, k)) for k in DRIVE_FIELDS}, "efficiency": float(d.efficiency)}


def drive_from_json(d: Mapping[str, Any] | None) -> DriveEnergy | None:
    if d is None:
        return None
    return DriveEnergy(**{k: np.asarray(float(d[k])) for k in DRIVE_FIELDS}, efficiency=np.asarray(float(d.get("efficiency", 0.9))))


def limit_check_to_json(c: LimitCheck) -> dict[str, Any]:
    """Every field of a :class:`~jaxpallet.records.LimitCheck` that is set (tuples as lists)."""
    out = {}
    for f in dataclasses.fields(LimitCheck):
        value = getattr(c, f.name)
        if value is not None:
            out[f.name] = list(value) if isinstance(value, tuple) else value
    return out


def limit_check_from_json(d: Mapping[str, Any]) -> LimitCheck:
    tuples = ("peak", "bound", "ratio", "labels")
    return LimitCheck(
        **{f.name: (tuple(d[f.name]) if f.name in tuples else d[f.name]) for f in dataclasses.fields(LimitCheck) if f.name in d}
    )


def feasibility_to_json(f: Feasibility) -> dict[str, Any]:
    """The ``limits`` block: feasible, tolerance, grid, worst, jerk_vs_345, reducer_ratio,
    per limit {peak, bound, ratio, unit, enforced}, spec."""
    worst = f.worst
    return {
        "feasible": f.feasible,
        "tolerance": f.tolerance,
        "grid": f.grid,
        "worst": {"limit": worst.limit, "joint": worst.joint, "ratio": worst.ratio},
        "jerk_vs_345": list(f.jerk_vs_345),
        "reducer_ratio": f.reducer_ratio,
        "limits": {k: limit_check_to_json(c) for k, c in f.limits.items()},
        "spec": dict(f.spec),
    }


def feasibility_from_json(d: Mapping[str, Any] | None) -> Feasibility | None:
    if not isinstance(d, Mapping) or "limits" not in d:
        return None
    checks = {k: limit_check_from_json(c) for k, c in d["limits"].items()}
    return Feasibility(
        limits=checks, tolerance=float(d["tolerance"]), grid=int(d["grid"]), jerk_vs_345=tuple(d["jerk_vs_345"]), spec=d.get("spec") or {}
    )


def timing_to_json(t: Timing) -> dict[str, float]:
    """Every field of :class:`~jaxpallet.records.Timing` that is set."""
    return {f.name: getattr(t, f.name) for f in dataclasses.fields(Timing) if getattr(t, f.name) is not None}


def timing_from_json(d: Mapping[str, Any] | None) -> Timing:
    d = d or {}
    return Timing(**{f.name: d[f.name] for f in dataclasses.fields(Timing) if f.name in d})


def _stop_from_text(text: str | None) -> tuple[StopReason, Fallback]:
    """The stop reason and fallback of results.json's ``stop_reason`` text."""
    if not text:
        return StopReason.EVALUATED, Fallback.NONE
    head = text.split(";")[0].strip()
    stop = StopReason(head) if head in {s.value for s in StopReason} else StopReason.EVALUATED
    fallback = Fallback.START if "the start, within the limits, is reported" in text else Fallback.NONE
    return stop, Fallback.INFEASIBLE if "infeasible:" in text else fallback


ENUMS = {"stop": StopReason, "fallback": Fallback}
"""The :class:`~jaxpallet.records.SearchInfo` fields that are enums: stored by their keys
(``REFINED``, ``START``), beside the ``stop_reason`` text results.json has always held."""


def search_info_to_json(info: SearchInfo, f: Feasibility) -> dict[str, Any]:
    """The search's keys of a run record (at its top level, as they always were): every
    field of :class:`~jaxpallet.records.SearchInfo` that is set (enums by their keys), and
    the stop reason in words."""
    out: dict[str, Any] = {}
    for field in dataclasses.fields(SearchInfo):
        value = getattr(info, field.name)
        if field.name in ENUMS:
            out[field.name] = value.name
        elif isinstance(value, Verdict):
            out[field.name] = value.value  # (the text it has always been)
        elif value is not None:
            out[field.name] = list(value) if isinstance(value, tuple) else value
    out["stop_reason"] = info.stop_text(f)
    return out


def search_info_from_json(d: Mapping[str, Any]) -> SearchInfo | None:
    """The search info of a run record of this or an earlier version (which stored the
    stop reason and fallback only in words)."""
    if "stop_reason" not in d and "refine_stage_energy" not in d and "history" not in d:
        return None
    stop, fallback = _stop_from_text(d.get("stop_reason"))
    enums = {"stop": StopReason[d["stop"]] if "stop" in d else stop, "fallback": Fallback[d["fallback"]] if "fallback" in d else fallback}
    values = {}
    for field in dataclasses.fields(SearchInfo):
        if field.name in enums:
            values[field.name] = enums[field.name]
        elif field.name == "served":
            values[field.name] = Verdict(d["served"]) if d.get("served") else None  # ("" before the verdict was typed)
        elif d.get(field.name) is not None:
            value = d[field.name]
            values[field.name] = tuple(value) if isinstance(value, list) else value
    return SearchInfo(**values)


# ----------------------------------------------------------------------------- runs


def run_to_json(r: RunRecord) -> dict[str, Any]:
    """One run as results.json's ``trajectories`` hold it."""
    out: dict[str, Any] = {
        "name": r.name,
        "law": r.law,
        "M": r.M,
        "samples": r.samples,
        "seed": r.seed,
        "search": None if r.search is None else dict(r.search),
        "boundary_jerk": r.boundary_jerk,
        "scale_power": r.scale_power,
    }
    if r.decision_dim is not None:
        out.update(decision_dim=r.decision_dim, synthesis=r.synthesis)
    out.update(energy=energy_to_json(r.energy), jerk=_jerk_to_json(r.jerk), boundary_error=r.boundary_error)
    if r.drive is not None:
        out["drive"] = drive_to_json(r.drive)
    if r.quadrature_change_at_2N is not None:
        out["quadrature_change_at_2N"] = r.quadrature_change_at_2N
    if r.limits is not None:
        out.update(limits=feasibility_to_json(r.limits), feasible=r.limits.feasible)
    out.update(search_info_to_json(r.search_info, r.limits) if r.search_info is not None else {"evaluations": 1})
    out["time"] = timing_to_json(r.time)
    if r.reduction is not None:
        red = r.reduction
        out["reduction_vs_baseline"] = {
            "baseline": red.baseline,
            "accounting": red.accounting,
            "total_pct": red.total_pct,
            "dissipation_pct": red.dissipation_pct,
        }
    if r.gap is not None:
        out["best_known"] = {"energy_J": r.gap.best_known_J, "gap_pct": r.gap.gap_pct, "method": r.gap.method}
    return out


def _jerk_to_json(j: JerkSummary) -> dict[str, list[float]]:
    return {"peak": list(j.peak), "rms": list(j.rms)}


def run_from_json(d: Mapping[str, Any]) -> RunRecord:
    """A run record written by this or an earlier version (keys it lacks read as None)."""
    red, gap = d.get("reduction_vs_baseline"), d.get("best_known")
    return RunRecord(
        name=str(d["name"]),
        law=str(d["law"]),
        M=d.get("M"),
        samples=int(d.get("samples", 1000)),
        seed=d.get("seed"),
        search=d["search"] if isinstance(d.get("search"), Mapping) else ({"name": d["search"]} if d.get("search") else None),
        boundary_jerk=str(d.get("boundary_jerk", "free")),
        scale_power=float(d.get("scale_power", 2.0)),
        energy=energy_from_json(d["energy"]),
        drive=drive_from_json(d.get("drive")),
        jerk=JerkSummary(peak=tuple(d["jerk"]["peak"]), rms=tuple(d["jerk"]["rms"])),
        boundary_error=float(d.get("boundary_error", 0.0)),
        limits=feasibility_from_json(d.get("limits")),
        time=timing_from_json(d.get("time")),
        decision_dim=d.get("decision_dim"),
        synthesis=d.get("synthesis"),
        quadrature_change_at_2N=d.get("quadrature_change_at_2N"),
        search_info=search_info_from_json(d),
        reduction=None if not red else Reduction(red["baseline"], red.get("accounting", "paper"), red["total_pct"], red["dissipation_pct"]),
        gap=None if not gap else Gap(best_known_J=gap["energy_J"], gap_pct=gap["gap_pct"], method=gap.get("method", "")),
    )


# ----------------------------------------------------------------------------- sweeps


def pack(z: np.ndarray) -> str:
    """A (3, k) decision vector as base64 of little-endian float64."""
    return base64.b64encode(np.asarray(z, dtype="<f8").tobytes()).decode()


def unpack(text: str) -> np.ndarray:
    """(3, k) from :func:`pack`."""
    return np.frombuffer(base64.b64decode(text), dtype="<f8").reshape(3, -1).copy()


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
    """One order of a sweep as a sweep.jsonl line."""
    r, info = s.run, s.run.search_info or SearchInfo()
    run = run_to_json(r)
    out: dict[str, Any] = {
        "M": r.M,
        "bucket": s.bucket,
        "samples": r.samples,
        "report_samples": s.report_samples,
        "search": (r.search or {}).get("name", ""),
        "strategy": s.strategy,
        "seed": r.seed,
        "warm_start": s.warm_start,
        "sweep_warm_starts": s.sweep_warm_starts,
        "started_from": s.started_from,
        "chosen": s.chosen,
        "search_energy": s.search_energy,
        **{k: run[k] for k in SWEEP_RUN_KEYS if k in run},
        "evaluations": info.evaluations,
        "generations": info.generations,
        "restarts": s.restarts,
        "time": timing_to_json(r.time),
        "z": pack(s.z),
    }
    out.update(fingerprint=s.fingerprint, energy_345=s.energy_345)
    return out


def sweep_from_json(d: Mapping[str, Any]) -> SweepRecord:
    """A sweep.jsonl line."""
    run = run_from_json({**d, "name": f"M = {d['M']}", "law": "fourier", "search": {"name": d.get("search", "")}})
    info = SearchInfo(
        strategy=str(d.get("strategy", "")), evaluations=int(d.get("evaluations", 0)), generations=int(d.get("generations", 0))
    )
    return SweepRecord(
        run=dataclasses.replace(run, search_info=info),
        bucket=int(d.get("bucket", d["M"])),
        report_samples=int(d.get("report_samples", d.get("samples", 0))),
        restarts=int(d.get("restarts", 1)),
        warm_start=bool(d.get("warm_start", False)),
        sweep_warm_starts=bool(d.get("sweep_warm_starts", d.get("warm_start", False))),
        started_from=d.get("started_from", "poly345"),
        chosen=str(d.get("chosen", "search")),
        search_energy=float(d.get("search_energy", d["energy"]["sum"]["total"])),
        z=unpack(d["z"]),
        strategy=str(d.get("strategy", "")),
        fingerprint=str(d.get("fingerprint", "")),
        energy_345=d.get("energy_345"),
    )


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
