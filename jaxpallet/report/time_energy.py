"""The time-energy trade-off's report: time_energy.csv, time_energy.json, a table and the figure."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from jaxpallet.io.files import atomic_write
from jaxpallet.report.plotting import pyplot, save_figure

COLUMNS = ("T_s", "energy_opt_J", "energy_345_J", "energy_4567_J", "bus_opt_J", "feasible_opt", "feasible_345", "feasible_4567")


def table(rows: Sequence[Mapping[str, Any]]) -> str:
    """The trade-off as a Markdown table."""
    lines = ["| T s | optimum J | 3-4-5 J | 4-5-6-7 J | optimum within limits | 3-4-5 within limits |", "|---:|---:|---:|---:|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['T_s']:.4f} | {r['energy_opt_J']:.2f} | {r['energy_345_J']:.2f} | {r['energy_4567_J']:.2f} | "
            f"{'yes' if r['feasible_opt'] else 'no'} | {'yes' if r['feasible_345'] else 'no'} |"
        )
    return "\n".join(lines)


def write(out: Path, result: Mapping[str, Any], meta: Mapping[str, Any]) -> list[Path]:
    """time_energy.csv (one row per duration) and time_energy.json (everything)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in result["rows"]:
        w.writerow([f"{r[k]:.6f}" if isinstance(r[k], float) else str(r[k]).lower() for k in COLUMNS])
    atomic_write(out / "time_energy.csv", buf.getvalue())
    atomic_write(out / "time_energy.json", json.dumps({**meta, **result}, indent=1))
    return [out / "time_energy.csv", out / "time_energy.json"]


def figure(out: Path, result: Mapping[str, Any]) -> Path:
    """time_energy.png: the three laws' energy against the duration, T_min marked."""
    plt = pyplot()
    rows = result["rows"]
    T = [r["T_s"] for r in rows]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for key, label, style in (("345", "3-4-5", "s--"), ("4567", "4-5-6-7", "d--"), ("opt", "optimum (within the limits)", "o-")):
        ax.plot(T, [r[f"energy_{key}_J"] for r in rows], style, label=label, ms=4)
    bad = [r for r in rows if not r["feasible_345"]]
    if bad:
        ax.plot([r["T_s"] for r in bad], [r["energy_345_J"] for r in bad], "rx", ms=8, label="3-4-5 outside the limits")
    ax.axvline(result["T_min_s"], color="grey", lw=0.8)
    ax.annotate("T_min", (result["T_min_s"], ax.get_ylim()[1]), textcoords="offset points", xytext=(3, -12), fontsize=8)
    ax.set_xlabel("duration T (s)")
    ax.set_ylabel("total energy (J)")
    ax.set_title("Time-energy trade-off")
    ax.legend(fontsize=8)
    return save_figure(fig, out / "time_energy.png")
