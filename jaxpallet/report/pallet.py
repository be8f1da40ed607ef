"""A pallet's report: moves.csv (one row per transfer), pallet.json (totals per energy
accounting), the printed totals, a top view of the pallet coloured by each case's saving,
and the energy per layer."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from jaxpallet.io.files import atomic_write
from jaxpallet.model.drive import ACCOUNTINGS
from jaxpallet.report.plotting import pyplot, save_figure

COLUMNS = (
    "layer", "case", "leg", "X0_m", "Y0_m", "Z0_m", "Phi0_rad", "X1_m", "Y1_m", "Z1_m", "Phi1_rad", "payload_kg", "T_s",
    "energy_345_J", "energy_4567_J", "energy_opt_J", "saving_vs_345_pct", "saving_vs_4567_pct", "feasible", "broken_limit",
    "peak_jerk_ratio",
)  # fmt: skip
"""moves.csv's columns: poses (X, Y, Z, Φ) at the start (0) and end (1) of the transfer."""


def moves_csv(rows: Sequence[Mapping[str, Any]]) -> str:
    """moves.csv: one header line, one row per transfer."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in rows:
        w.writerow(
            [r["layer"], r["case"], r["leg"], *(f"{v:.6f}" for v in r["start"]), *(f"{v:.6f}" for v in r["end"]),
             f"{r['payload_kg']:g}", f"{r['T_s']:.6g}", *(f"{r[k]:.6f}" for k in COLUMNS[13:18]),
             str(r["feasible"]).lower(), r["broken_limit"], f"{r['peak_jerk_ratio']:.4f}"]
        )  # fmt: skip
    return buf.getvalue()


def summary(totals: Mapping[str, Any]) -> str:
    """The pallet's totals as a Markdown table, one row per accounting."""
    lines = [
        "| accounting | optimum kWh | 3-4-5 kWh | 4-5-6-7 kWh | Wh per case | saving vs 3-4-5 | vs 4-5-6-7 | transfers only vs 3-4-5 |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for a in ACCOUNTINGS:
        t = totals[a]
        k = t["pallet_kWh"]
        lines.append(
            f"| {a} | {k['opt']:.5f} | {k['345']:.5f} | {k['4567']:.5f} | {t['per_case_Wh']['opt']:.3f} | "
            f"{t['saving_vs_345_pct']:.2f}% | {t['saving_vs_4567_pct']:.2f}% | {t['transfer_saving_vs_345_pct']:.2f}% |"
        )
    return "\n".join(lines)


def figures(out: Path, rows: Sequence[Mapping[str, Any]], spec: Any) -> list[Path]:
    """pallet_top.png (each case's place point, coloured by its cycle's transfer saving
    against 3-4-5, one panel per distinct layer arrangement) and pallet_layers.png."""
    plt = pyplot()
    by_case: dict[tuple[int, int], dict[str, float]] = {}
    for r in rows:
        place = r["end"] if r["leg"] == "loaded" else r["start"]
        c = by_case.setdefault((r["layer"], r["case"]), {"x": place[0], "y": place[1], "phi": place[3], "opt": 0.0, "345": 0.0})
        c["opt"] += r["energy_opt_J"]
        c["345"] += r["energy_345_J"]
    for c in by_case.values():
        c["saving"] = 100.0 * (1 - c["opt"] / c["345"])
    from matplotlib import cm, colors
    from matplotlib.patches import Polygon

    layers = sorted({k[0] for k in by_case})
    shown = layers[:2]
    fig, axes = plt.subplots(1, len(shown), figsize=(4.6 * len(shown), 5.0), squeeze=False)
    norm = colors.Normalize(vmin=min(c["saving"] for c in by_case.values()), vmax=max(c["saving"] for c in by_case.values()))
    length, width = float(spec.case[0]), float(spec.case[1])
    pick = np.asarray(spec.pick, dtype=float)
    for ax, layer in zip(axes[0], shown, strict=True):
        for (ly, _), c in by_case.items():
            if ly != layer:
                continue
            saving = c["saving"]
            u = np.array([np.cos(c["phi"]), np.sin(c["phi"])])
            v = np.array([-u[1], u[0]])
            centre = np.array([c["x"], c["y"]])
            corners = [centre + sx * 0.5 * length * u + sy * 0.5 * width * v for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
            ax.add_patch(Polygon(corners, closed=True, facecolor=cm.viridis(norm(saving)), edgecolor="k", lw=0.6))
            ax.annotate(f"{saving:.1f}", tuple(centre), ha="center", va="center", fontsize=7, color="w")
        ax.plot([0], [0], "k^", ms=9)
        ax.annotate("robot base", (0, 0), textcoords="offset points", xytext=(6, 6), fontsize=8)
        ax.plot([pick[0]], [pick[1]], "ko", ms=6)
        ax.annotate("pick", (pick[0], pick[1]), textcoords="offset points", xytext=(6, -10), fontsize=8)
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.margins(0.08)
        ax.set_xlabel("X (m)")
        ax.set_ylabel("Y (m)")
        ax.set_title(f"layer {layer}: transfer saving vs 3-4-5 (%)")
        fig.colorbar(cm.ScalarMappable(norm=norm, cmap="viridis"), ax=ax, shrink=0.8)
    paths = [save_figure(fig, out / "pallet_top.png")]
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    per = {ly: {"opt": 0.0, "345": 0.0, "4567": 0.0} for ly in layers}
    for r in rows:
        for k, key in (("opt", "energy_opt_J"), ("345", "energy_345_J"), ("4567", "energy_4567_J")):
            per[r["layer"]][k] += r[key] / 1000.0
    w = 0.27
    for i, (k, label) in enumerate((("345", "3-4-5"), ("4567", "4-5-6-7"), ("opt", "optimum"))):
        ax.bar(np.asarray(layers) + (i - 1) * w, [per[ly][k] for ly in layers], width=w, label=label)
    ax.set_xlabel("layer")
    ax.set_ylabel("transfer energy (kJ)")
    ax.set_title("Energy per layer (paper's accounting, transfers)")
    ax.legend()
    paths.append(save_figure(fig, out / "pallet_layers.png"))
    return paths


def write(out: Path, result: Mapping[str, Any], meta: Mapping[str, Any]) -> list[Path]:
    """moves.csv and pallet.json in ``out``."""
    atomic_write(out / "moves.csv", moves_csv(result["rows"]))
    doc = {**meta, **{k: v for k, v in result.items() if k != "rows"}, "moves": list(result["rows"])}
    atomic_write(out / "pallet.json", json.dumps(doc, indent=1, default=float))
    return [out / "moves.csv", out / "pallet.json"]
