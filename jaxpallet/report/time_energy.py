"""The time-energy trade-off's report: time_energy.csv, time_energy.json, a table and the figure."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from jaxpallet.io.files import atomic_write
from jaxpallet.report.plotting import pyplot, save_figure
from jaxpallet.studies.time_energy import TimeEnergy

COLUMNS = ("T_s", "energy_opt_J", "energy_345_J", "energy_4567_J", "bus_opt_J", "feasible_opt", "feasible_345", "feasible_4567")


def rows_of(result: TimeEnergy) -> list[dict[str, Any]]:
    """One row per duration (time_energy.csv's columns)."""
    return [
        {
            "T_s": p.T,
            "energy_opt_J": p.optimum.total,
            "energy_345_J": p.poly345.total,
            "energy_4567_J": p.poly4567.total,
            "bus_opt_J": float(p.optimum.drive.shared_bus),
            "feasible_opt": p.optimum.feasible,
            "feasible_345": p.poly345.feasible,
            "feasible_4567": p.poly4567.feasible,
        }
        for p in result.points
    ]


def table(rows: Sequence[Mapping[str, Any]]) -> str:
    """The trade-off as a Markdown table."""
    lines = ["| T s | optimum J | 3-4-5 J | 4-5-6-7 J | optimum within limits | 3-4-5 within limits |", "|---:|---:|---:|---:|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['T_s']:.4f} | {r['energy_opt_J']:.2f} | {r['energy_345_J']:.2f} | {r['energy_4567_J']:.2f} | "
            f"{'yes' if r['feasible_opt'] else 'no'} | {'yes' if r['feasible_345'] else 'no'} |"
        )
    return "\n".join(lines)


def write(out: Path, result: TimeEnergy, meta: Mapping[str, Any]) -> list[Path]:
    """time_energy.csv (one row per duration) and time_energy.json (everything)."""
    rows = rows_of(result)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in rows:
        w.writerow([f"{r[k]:.6f}" if isinstance(r[k], float) else str(r[k]).lower() for k in COLUMNS])
    atomic_write(out / "time_energy.csv", buf.getvalue())
    bisection = [dataclasses.asdict(t) for t in result.trials]
    doc = {**meta, "T_min_s": result.T_min_s, "speed_bound_s": result.speed_bound_s, "bisection": bisection, "rows": rows}
    atomic_write(out / "time_energy.json", json.dumps(doc, indent=1))
    return [out / "time_energy.csv", out / "time_energy.json"]


def figure(out: Path, result: TimeEnergy) -> Path:
    """time_energy.png: the three laws' energy against the duration, T_min marked."""
    plt = pyplot()
    rows = rows_of(result)
    T = [r["T_s"] for r in rows]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for key, label, style in (("345", "3-4-5", "s--"), ("4567", "4-5-6-7", "d--"), ("opt", "optimum (within the limits)", "o-")):
        ax.plot(T, [r[f"energy_{key}_J"] for r in rows], style, label=label, ms=4)
    bad = [r for r in rows if not r["feasible_345"]]
    if bad:
        ax.plot([r["T_s"] for r in bad], [r["energy_345_J"] for r in bad], "rx", ms=8, label="3-4-5 outside the limits")
    ax.axvline(result.T_min_s, color="grey", lw=0.8)
    ax.annotate("T_min", (result.T_min_s, ax.get_ylim()[1]), textcoords="offset points", xytext=(3, -12), fontsize=8)
    ax.set_xlabel("duration T (s)")
    ax.set_ylabel("total energy (J)")
    ax.set_title("Time-energy trade-off")
    ax.legend(fontsize=8)
    return save_figure(fig, out / "time_energy.png")
