"""A pallet's report: moves.csv (one row per transfer), pallet.json (totals per energy
accounting), the printed totals, a top view of the pallet coloured by each case's saving,
and the energy per layer."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from jaxpallet.io.files import atomic_write
from jaxpallet.io.record_json import drive_to_json
from jaxpallet.model.drive import ACCOUNTINGS
from jaxpallet.plan.pallet import Move, PalletPlan, Segment
from jaxpallet.report.plotting import pyplot, save_figure

COLUMNS = (
    "layer", "case", "leg", "X0_m", "Y0_m", "Z0_m", "Phi0_rad", "X1_m", "Y1_m", "Z1_m", "Phi1_rad", "payload_kg", "T_s",
    "energy_345_J", "energy_4567_J", "energy_opt_J", "saving_vs_345_pct", "saving_vs_4567_pct", "feasible", "broken_limit",
    "peak_jerk_ratio", "started_from", "planning_s",
)  # fmt: skip
"""moves.csv's columns: poses (X, Y, Z, Φ) at the start (0) and end (1) of the transfer,
the three laws' energies, the optimum's savings (positive: less energy), whether it is
within the limits (else the limit broken), its peak jerk over the 3-4-5 law's, where its
search started (the polynomial path, a move planned before, the atlas, or a full search
where a warm answer was not good enough) and the seconds it took to plan."""


def energies(record) -> dict[str, float]:
    """A record's energy in every accounting, J."""
    return {"paper": record.total, **{k: float(getattr(record.drive, k)) for k in ACCOUNTINGS if k != "paper"}}


def move_row(m: Move) -> dict[str, Any]:
    """One transfer as a row: the move, its three energies, savings, feasibility, jerk,
    and its energies in every accounting (for pallet.json)."""
    t, opt = m.transfer.task, m.optimum
    e_opt, e345, e4567 = opt.total, m.poly345.total, m.poly4567.total
    info = opt.search_info
    return {
        "key": m.transfer.key,
        "layer": m.transfer.placement.layer,
        "case": m.transfer.placement.case,
        "leg": m.transfer.leg,
        "start": np.asarray(t.start).tolist(),
        "end": np.asarray(t.end).tolist(),
        "payload_kg": float(t.payload),
        "T_s": float(t.duration),
        "energy_345_J": e345,
        "energy_4567_J": e4567,
        "energy_opt_J": e_opt,
        "saving_vs_345_pct": 100.0 * (1.0 - e_opt / e345),
        "saving_vs_4567_pct": 100.0 * (1.0 - e_opt / e4567),
        "feasible": opt.feasible,
        "broken_limit": "" if opt.feasible else opt.limits.worst.describe(),
        "peak_jerk_ratio": m.peak_jerk_ratio,
        "started_from": "" if info is None else info.started_from,
        "planning_s": opt.time.batch_wall_s if opt.time.batch_wall_s is not None else opt.time.wall_s,
        "accountings": {"opt": energies(opt), "345": energies(m.poly345), "4567": energies(m.poly4567)},
    }


def moves_csv(rows: Sequence[Mapping[str, Any]]) -> str:
    """moves.csv: one header line, one row per transfer."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in rows:
        w.writerow(
            [r["layer"], r["case"], r["leg"], *(f"{v:.6f}" for v in r["start"]), *(f"{v:.6f}" for v in r["end"]),
             f"{r['payload_kg']:g}", f"{r['T_s']:.6g}", *(f"{r[k]:.6f}" for k in COLUMNS[13:18]),
             str(r["feasible"]).lower(), r["broken_limit"], f"{r['peak_jerk_ratio']:.4f}", r["started_from"], f"{r['planning_s']:.3f}"]
        )  # fmt: skip
    return buf.getvalue()


def _segment_energy(s: Segment, accounting: str) -> float:
    return float(getattr(s.energy, accounting))


def totals(rows: list[dict], segments: Mapping[str, Mapping[str, Segment]]) -> dict[str, Any]:
    """The pallet's energy per accounting: transfers alone and whole cycles (the vertical
    segments added), for the optimum and the two polynomial laws; kWh per pallet, Wh per
    case, savings (positive: less energy); energy per layer."""
    out: dict[str, Any] = {"cases": len(segments), "transfers": len(rows), "feasible": all(r["feasible"] for r in rows)}
    for a in ACCOUNTINGS:
        vertical = sum(_segment_energy(s, a) for seg in segments.values() for s in seg.values())
        law = {k: sum(r["accountings"][k][a] for r in rows) for k in ("opt", "345", "4567")}
        cycle = {k: v + vertical for k, v in law.items()}
        out[a] = {
            "transfers_J": law,
            "vertical_J": vertical,
            "pallet_J": cycle,
            "pallet_kWh": {k: v / 3.6e6 for k, v in cycle.items()},
            "per_case_Wh": {k: v / 3600.0 / max(len(segments), 1) for k, v in cycle.items()},
            "saving_vs_345_pct": 100.0 * (1.0 - cycle["opt"] / cycle["345"]),
            "saving_vs_4567_pct": 100.0 * (1.0 - cycle["opt"] / cycle["4567"]),
            "transfer_saving_vs_345_pct": 100.0 * (1.0 - law["opt"] / law["345"]),
            "transfer_saving_vs_4567_pct": 100.0 * (1.0 - law["opt"] / law["4567"]),
        }
    per_layer: dict[str, dict[str, float]] = {}
    for r in rows:
        layer = per_layer.setdefault(str(r["layer"]), {k: 0.0 for k in ("opt", "345", "4567")})
        for k in layer:
            layer[k] += r["accountings"][k]["paper"]
    for case, seg in segments.items():
        layer = per_layer.setdefault(str(int(case[1:3])), {k: 0.0 for k in ("opt", "345", "4567")})
        for k in layer:
            layer[k] += sum(_segment_energy(s, "paper") for s in seg.values())
    out["per_layer_J"] = per_layer
    out["infeasible"] = [f"{r['key']}: {r['broken_limit']}" for r in rows if not r["feasible"]]
    return out


def summary(t: Mapping[str, Any]) -> str:
    """The pallet's totals as a Markdown table, one row per accounting ("vs": the signed
    change, negative = less energy)."""
    lines = [
        "| accounting | optimum kWh | 3-4-5 kWh | 4-5-6-7 kWh | Wh per case | vs 3-4-5 | vs 4-5-6-7 | transfers vs 3-4-5 |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for a in ACCOUNTINGS:
        x, k = t[a], t[a]["pallet_kWh"]
        lines.append(
            f"| {a} | {k['opt']:.5f} | {k['345']:.5f} | {k['4567']:.5f} | {x['per_case_Wh']['opt']:.3f} | "
            f"{-x['saving_vs_345_pct']:+.2f}% | {-x['saving_vs_4567_pct']:+.2f}% | {-x['transfer_saving_vs_345_pct']:+.2f}% |"
        )
    return "\n".join(lines)


def _case_savings(rows: Sequence[Mapping[str, Any]]) -> dict[tuple[int, int], dict[str, float]]:
    by_case: dict[tuple[int, int], dict[str, float]] = {}
    for r in rows:
        place = r["end"] if r["leg"] == "loaded" else r["start"]
        c = by_case.setdefault((r["layer"], r["case"]), {"x": place[0], "y": place[1], "phi": place[3], "opt": 0.0, "345": 0.0})
        c["opt"] += r["energy_opt_J"]
        c["345"] += r["energy_345_J"]
    for c in by_case.values():
        c["saving"] = 100.0 * (1 - c["opt"] / c["345"])
    return by_case


def _top_view(ax, by_case, layer: int, norm, spec: Any) -> None:
    from matplotlib import cm
    from matplotlib.patches import Polygon

    length, width = float(spec.case[0]), float(spec.case[1])
    for (ly, _), c in by_case.items():
        if ly != layer:
            continue
        u = np.array([np.cos(c["phi"]), np.sin(c["phi"])])
        v = np.array([-u[1], u[0]])
        centre = np.array([c["x"], c["y"]])
        corners = [centre + sx * 0.5 * length * u + sy * 0.5 * width * v for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        ax.add_patch(Polygon(corners, closed=True, facecolor=cm.viridis(norm(c["saving"])), edgecolor="k", lw=0.6))
        ax.annotate(f"{c['saving']:.1f}", tuple(centre), ha="center", va="center", fontsize=7, color="w")
    pick = np.asarray(spec.pick, dtype=float)
    ax.plot([0], [0], "k^", ms=9)
    ax.annotate("robot base", (0, 0), textcoords="offset points", xytext=(6, 6), fontsize=8)
    ax.plot([pick[0]], [pick[1]], "ko", ms=6)
    ax.annotate("pick", (pick[0], pick[1]), textcoords="offset points", xytext=(6, -10), fontsize=8)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.margins(0.08)
    ax.set(xlabel="X (m)", ylabel="Y (m)", title=f"layer {layer}: transfer saving vs 3-4-5 (%)")


def _per_layer(out: Path, rows: Sequence[Mapping[str, Any]], layers: list[int]) -> Path:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    per = {ly: {"opt": 0.0, "345": 0.0, "4567": 0.0} for ly in layers}
    for r in rows:
        for k, key in (("opt", "energy_opt_J"), ("345", "energy_345_J"), ("4567", "energy_4567_J")):
            per[r["layer"]][k] += r[key] / 1000.0
    w = 0.27
    for i, (k, label) in enumerate((("345", "3-4-5"), ("4567", "4-5-6-7"), ("opt", "optimum"))):
        ax.bar(np.asarray(layers) + (i - 1) * w, [per[ly][k] for ly in layers], width=w, label=label)
    ax.set(xlabel="layer", ylabel="transfer energy (kJ)", title="Energy per layer (paper's accounting, transfers)")
    ax.legend()
    return save_figure(fig, out / "pallet_layers.png")


def figures(out: Path, rows: Sequence[Mapping[str, Any]], spec: Any) -> list[Path]:
    """pallet_top.png (each case's place point, coloured by its cycle's transfer saving
    against 3-4-5, one panel per distinct layer arrangement) and pallet_layers.png."""
    from matplotlib import cm, colors

    plt = pyplot()
    by_case = _case_savings(rows)
    layers = sorted({k[0] for k in by_case})
    shown = layers[:2]
    fig, axes = plt.subplots(1, len(shown), figsize=(4.6 * len(shown), 5.0), squeeze=False)
    savings = [c["saving"] for c in by_case.values()]
    norm = colors.Normalize(vmin=min(savings), vmax=max(savings))
    for ax, layer in zip(axes[0], shown, strict=True):
        _top_view(ax, by_case, layer, norm, spec)
        fig.colorbar(cm.ScalarMappable(norm=norm, cmap="viridis"), ax=ax, shrink=0.8)
    return [save_figure(fig, out / "pallet_top.png"), _per_layer(out, rows, layers)]


def write(out: Path, plan: PalletPlan, meta: Mapping[str, Any]) -> tuple[list[dict], dict[str, Any], list[Path]]:
    """moves.csv and pallet.json in ``out``; returns the rows, the totals and the files."""
    rows = [move_row(m) for m in plan.moves]
    t = totals(rows, plan.segments)
    segments = {
        case: {name: {**dataclasses.asdict(s), "energy": drive_to_json(s.energy)} for name, s in seg.items()}
        for case, seg in plan.segments.items()
    }
    retime = None if plan.retime is None else dataclasses.asdict(plan.retime)
    doc = {
        **meta,
        "segments": segments,
        "skipped": plan.skipped,
        "planning_s": plan.planning_s,
        "retime": retime,
        "totals": t,
        "moves": rows,
    }
    atomic_write(out / "moves.csv", moves_csv(rows))
    atomic_write(out / "pallet.json", json.dumps(doc, indent=1, default=float))
    return rows, t, [out / "moves.csv", out / "pallet.json"]
