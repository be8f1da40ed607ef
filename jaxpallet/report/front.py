"""The energy-jerk front's report: a table row per bound, front.json, front.csv and the
figure (total energy against peak jerk ratio, with the polynomial laws beside it)."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from jaxpallet.io.files import atomic_write
from jaxpallet.records import RunRecord
from jaxpallet.report.plotting import pyplot, save_figure


def front_rows(records: Sequence[RunRecord], e345: float) -> list[dict[str, Any]]:
    """The front as rows: bound, energy, saving vs 3-4-5 (positive: less energy), peak jerk
    ratio per joint, peak reducer-torque ratio, feasible."""
    rows = []
    for r in records:
        worst = r.limits.worst
        rows.append(
            {
                "point": r.name,
                "bound_vs_345": r.limits.spec["jerk_vs_345"],
                "total_J": r.total,
                "saving_vs_345_pct": 100.0 * (1.0 - r.total / e345),
                "jerk_vs_345": list(r.limits.jerk_vs_345),
                "reducer_ratio": r.limits.reducer_ratio,
                "feasible": r.feasible,
                "worst": {"limit": worst.limit, "joint": worst.joint, "ratio": worst.ratio},
                "wall_s": r.time.wall_s,
            }
        )
    return rows


HEADER = "| point | bound (x 3-4-5 jerk) | total J | vs 3-4-5 | peak jerk / 3-4-5 (w, s, e) | reducer / allowable | feasible | wall s |"


def row_markdown(row: Mapping[str, Any]) -> str:
    """One row of the front's table."""
    bound = "none" if row["bound_vs_345"] is None else f"{row['bound_vs_345']:g}"
    jerk = ", ".join("-" if v is None else f"{v:.4g}" for v in row["jerk_vs_345"])
    feasible = "yes" if row["feasible"] else f"no ({row['worst']['limit']} {row['worst']['ratio']:.3f}x)"
    return (
        f"| {row['point']} | {bound} | {row['total_J']:.2f} | {-row['saving_vs_345_pct']:+.1f}% | {jerk} | "
        f"{row['reducer_ratio']:.3f} | {feasible} | {row['wall_s']:.1f} |"
    )


def table(rows: Sequence[Mapping[str, Any]]) -> str:
    """The front as a Markdown table."""
    return "\n".join([HEADER, "|---|---:|---:|---:|---|---:|---|---:|", *map(row_markdown, rows)])


def write(out: Path, rows: Sequence[Mapping[str, Any]], baselines: Mapping[str, Mapping[str, Any]], meta: Mapping[str, Any]) -> None:
    """front.json (rows, baselines, settings), front.csv and jerk_front.png in ``out``."""
    atomic_write(out / "front.json", json.dumps({**meta, "baselines": baselines, "front": list(rows)}, indent=1))
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(
        [
            "point",
            "bound_vs_345",
            "total_J",
            "saving_vs_345_pct",
            "jerk_vs_345_w",
            "jerk_vs_345_s",
            "jerk_vs_345_e",
            "reducer_ratio",
            "feasible",
        ]
    )
    for r in rows:
        w.writerow(
            [
                r["point"],
                r["bound_vs_345"],
                f"{r['total_J']:.6f}",
                f"{r['saving_vs_345_pct']:.4f}",
                *r["jerk_vs_345"],
                f"{r['reducer_ratio']:.6f}",
                r["feasible"],
            ]
        )
    atomic_write(out / "front.csv", buf.getvalue())
    figure(out / "jerk_front.png", rows, baselines)


def figure(path: Path, rows: Sequence[Mapping[str, Any]], baselines: Mapping[str, Mapping[str, Any]]) -> Path:
    """Total energy against the peak jerk ratio (largest over joints), log scale."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    bounded = [r for r in rows if r["bound_vs_345"] is not None]
    x = [max(v for v in r["jerk_vs_345"] if v is not None) for r in bounded]
    ax.plot(x, [r["total_J"] for r in bounded], "o-", label="optimum under the bound (torque, speed limits on)")
    for r in rows:
        if r["bound_vs_345"] is None:
            ax.plot(max(v for v in r["jerk_vs_345"] if v is not None), r["total_J"], "s", ms=8, label="no jerk bound")
    for name, b in baselines.items():
        ax.plot(b["jerk_ratio"], b["total_J"], "^", ms=8, label=f"{name} ({b['total_J']:.1f} J)")
    ax.set_xscale("log")
    ax.set(xlabel="peak jerk / 3-4-5 law's peak jerk (largest over joints)", ylabel="total energy W_S (J)", title="Energy against jerk")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return save_figure(fig, path)
