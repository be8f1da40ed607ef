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

import jax.numpy as jnp
import numpy as np

from jaxpallet.cell.detour import clears
from jaxpallet.cell.pallet import Move, PalletPlan, Segment
from jaxpallet.io.files import atomic_write
from jaxpallet.io.record_json import drive_to_json
from jaxpallet.model.drive import ACCOUNTINGS
from jaxpallet.report.geometry import paths_figure
from jaxpallet.report.plotting import pyplot, save_figure

COLUMNS = (
    "layer", "case", "leg", "X0_m", "Y0_m", "Z0_m", "Phi0_rad", "X1_m", "Y1_m", "Z1_m", "Phi1_rad", "payload_kg", "T_s",
    "energy_345_J", "energy_4567_J", "energy_opt_J", "saving_vs_345_pct", "saving_vs_4567_pct", "feasible", "broken_limit",
    "peak_jerk_ratio", "started_from", "planning_s",
    "clearance_opt_m", "closest_opt", "collides_opt", "clearance_345_m", "collides_345", "clearance_4567_m", "collides_4567",
    "detour_345_m", "energy_345_clear_J", "detour_4567_m", "energy_4567_clear_J", "saving_vs_345_clear_pct",
    "energy_free_J", "price_of_clearance_pct",
)  # fmt: skip
"""moves.csv's columns: poses (X, Y, Z, Φ) at the start (0) and end (1) of the transfer,
the three laws' energies, the optimum's savings (positive: less energy), whether it is
within the limits (else the limit broken), its peak jerk over the 3-4-5 law's, where its
search started (the polynomial path, a move planned before, the atlas, or a full search
where a warm answer was not good enough) and the seconds it took to plan. With a cell:
each law's least clearance to the obstacles (m; the optimum's closest obstacle named) and
whether the polynomial laws collide (clearance below the margin); where one does, the
detour (m, its path lifted at the middle) that clears it and that motion's energy, and the
optimum's saving against the collision-free 3-4-5 motion; the same move's optimum without
the cell and the price of clearance (the optimum's energy over it, +%). Empty where it
does not apply."""


def _clearance(record) -> tuple[float | None, str]:
    check = None if record is None else record.limits.limits.get("clearance")
    return (None, "") if check is None else (float(check.peak[0]), check.label(0))


def _collides(record) -> bool | None:
    c = _clearance(record)[0]
    return None if c is None else bool(record.limits.limits["clearance"].ratio[0] > 1.0 + record.limits.tolerance)


def _detour(record) -> float | None:
    if record is None:
        return None
    return float(record.name.split("+")[1].split(" ")[0]) if "+" in record.name else 0.0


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
        "clearance_opt_m": _clearance(opt)[0],
        "closest_opt": _clearance(opt)[1],
        "collides_opt": _collides(opt),
        "clearance_345_m": _clearance(m.poly345)[0],
        "collides_345": _collides(m.poly345),
        "clearance_4567_m": _clearance(m.poly4567)[0],
        "collides_4567": _collides(m.poly4567),
        "detour_345_m": _detour(m.poly345_clear),
        "energy_345_clear_J": None if m.poly345_clear is None else m.poly345_clear.total,
        "detour_4567_m": _detour(m.poly4567_clear),
        "energy_4567_clear_J": None if m.poly4567_clear is None else m.poly4567_clear.total,
        "saving_vs_345_clear_pct": 100.0 * (1.0 - e_opt / m.clear_baseline("poly345").total),
        "energy_free_J": None if m.free is None else m.free.total,
        "price_of_clearance_pct": None if m.free is None else 100.0 * (e_opt / m.free.total - 1.0),
        "accountings": {
            "opt": energies(opt),
            "345": energies(m.poly345),
            "4567": energies(m.poly4567),
            "345_clear": energies(m.clear_baseline("poly345")),
            "4567_clear": energies(m.clear_baseline("poly4567")),
            **({} if m.free is None else {"free": energies(m.free)}),
        },
    }


def moves_csv(rows: Sequence[Mapping[str, Any]]) -> str:
    """moves.csv: one header line, one row per transfer."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    cell = lambda v: "" if v is None else (str(v).lower() if isinstance(v, bool) else (f"{v:.6f}" if isinstance(v, float) else str(v)))
    for r in rows:
        w.writerow(
            [r["layer"], r["case"], r["leg"], *(f"{v:.6f}" for v in r["start"]), *(f"{v:.6f}" for v in r["end"]),
             f"{r['payload_kg']:g}", f"{r['T_s']:.6g}", *(f"{r[k]:.6f}" for k in COLUMNS[13:18]),
             str(r["feasible"]).lower(), r["broken_limit"], f"{r['peak_jerk_ratio']:.4f}", r["started_from"], f"{r['planning_s']:.3f}",
             *(cell(r[k]) for k in COLUMNS[23:])]
        )  # fmt: skip
    return buf.getvalue()


def _segment_energy(s: Segment, accounting: str) -> float:
    return float(getattr(s.energy, accounting))


def totals(rows: list[dict], segments: Mapping[str, Mapping[str, Segment]]) -> dict[str, Any]:
    """The pallet's energy per accounting: transfers alone and whole cycles (the vertical
    segments added), for the optimum and the two polynomial laws; kWh per pallet, Wh per
    case, savings (positive: less energy); energy per layer."""
    out: dict[str, Any] = {"cases": len(segments), "transfers": len(rows), "feasible": all(r["feasible"] for r in rows)}
    kinds = [k for k in ("opt", "345", "4567", "345_clear", "4567_clear", "free") if all(k in r["accountings"] for r in rows)]
    for a in ACCOUNTINGS:
        vertical = sum(_segment_energy(s, a) for seg in segments.values() for s in seg.values())
        law = {k: sum(r["accountings"][k][a] for r in rows) for k in kinds}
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
            "transfer_saving_vs_345_clear_pct": 100.0 * (1.0 - law["opt"] / law["345_clear"]),
            "transfer_saving_vs_4567_clear_pct": 100.0 * (1.0 - law["opt"] / law["4567_clear"]),
            **({"price_of_clearance_pct": 100.0 * (law["opt"] / law["free"] - 1.0)} if "free" in law else {}),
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
    if rows and rows[0]["clearance_opt_m"] is not None:  # a cell was given
        out["collisions"] = {law: [r["key"] for r in rows if r[f"collides_{law}"]] for law in ("opt", "345", "4567")}
        out["worst_clearance_m"] = {law: min(r[f"clearance_{law}_m"] for r in rows) for law in ("opt", "345", "4567")}
        prices = [r["price_of_clearance_pct"] for r in rows if r["price_of_clearance_pct"] is not None]
        out["median_price_of_clearance_pct"] = float(np.median(prices)) if prices else None
    return out


def summary(t: Mapping[str, Any]) -> str:
    """The pallet's totals as a Markdown table, one row per accounting ("vs": the signed
    change, negative = less energy; "clear": against the polynomial laws made
    collision-free), and with a cell what collided and the price of clearance."""
    lines = [
        "| accounting | optimum kWh | 3-4-5 kWh | 4-5-6-7 kWh | Wh per case | vs 3-4-5 | vs 4-5-6-7 | transfers vs 3-4-5 "
        "| vs 3-4-5 clear |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for a in ACCOUNTINGS:
        x, k = t[a], t[a]["pallet_kWh"]
        lines.append(
            f"| {a} | {k['opt']:.5f} | {k['345']:.5f} | {k['4567']:.5f} | {x['per_case_Wh']['opt']:.3f} | "
            f"{-x['saving_vs_345_pct']:+.2f}% | {-x['saving_vs_4567_pct']:+.2f}% | {-x['transfer_saving_vs_345_pct']:+.2f}% | "
            f"{-x['transfer_saving_vs_345_clear_pct']:+.2f}% |"
        )
    c = t.get("collisions") or {}
    if c:
        w = t["worst_clearance_m"]
        lines.append(
            f"\nclearance (margin kept by every transfer): optimum collides in {len(c['opt'])}, 3-4-5 in {len(c['345'])}, "
            f"4-5-6-7 in {len(c['4567'])} of {t['transfers']}; least clearance {w['opt']:.3f} / {w['345']:.3f} / {w['4567']:.3f} m"
        )
        if t["paper"].get("price_of_clearance_pct") is not None:
            lines.append(
                f"price of clearance: {t['paper']['price_of_clearance_pct']:+.2f}% of the transfers' energy "
                f"(median move {t['median_price_of_clearance_pct']:+.2f}%)"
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


def _tool(robot: Any, move: Move, law: str) -> np.ndarray:
    """The tool's poses (X, Y, Z, Φ) along a move's optimum (``opt``) or a polynomial law."""
    from jaxpallet.model.kinematics import forward_kinematics
    from jaxpallet.plan.api import Result, plan_of

    task = move.transfer.task
    t = np.linspace(0.0, float(task.duration), 301)
    if law == "opt":
        q = Result(robot, task, plan_of(move.optimum), move.optimum, move.z).motion(t).q
    else:
        from jaxpallet.model.task import joint_boundary
        from jaxpallet.motion.polynomial import polynomial

        q0, qf = joint_boundary(robot, task)
        q = polynomial(law, q0, qf, task.duration, jnp.asarray(t)).q
    return np.asarray(forward_kinematics(robot, q))


def figure_3d(out: Path, plan: PalletPlan, robot: Any, spec: Any) -> Path | None:
    """pallet_3d.png: the stack as it stands when a chosen loaded move runs (the cases still
    to come faint), the board and conveyor; that move's optimum and 3-4-5 paths, its
    return's optimum, and the loaded move of the last case; each path's closest approach to
    its obstacles marked. The chosen move: the one whose 3-4-5 law goes deepest into the
    stack, else the one whose clearance costs the most energy."""
    from jaxpallet.model.pallet import case_box

    loaded = [m for m in plan.moves if m.transfer.leg == "loaded" and m.transfer.cell is not None and m.z is not None]
    if not loaded:
        return None
    depth = lambda m: float(m.poly345.limits.limits["clearance"].peak[0])
    price = lambda m: 0.0 if m.free is None else m.optimum.total / m.free.total
    collided = [m for m in loaded if not clears(m.poly345)]
    tight = min(collided, key=depth) if collided else max(loaded, key=price)
    back = next((m for m in plan.moves if m.transfer.placement == tight.transfer.placement and m.transfer.leg == "return"), None)
    last = loaded[-1]
    placed = [b for b in tight.transfer.cell.obstacles if b.name.startswith(("case", "layer"))]
    fixed = [b for b in tight.transfer.cell.obstacles if not b.name.startswith(("case", "layer"))]
    shown = {b.name for b in placed}
    later = [case_box(spec, m.transfer.placement) for m in plan.moves if m.transfer.leg == "loaded"]
    later = [b for b in later if b.name not in shown and b.centre[2] > 0]
    paths = [
        (f"{tight.transfer.key}: optimum", _tool(robot, tight, "opt"), tight.transfer.cell, "-"),
        (f"{tight.transfer.key}: 3-4-5", _tool(robot, tight, "poly345"), tight.transfer.cell, ":"),
    ]
    if back is not None and back.z is not None:
        paths.append((f"{back.transfer.key}: optimum", _tool(robot, back, "opt"), back.transfer.cell, "--"))
    if last is not tight:
        paths.append((f"{last.transfer.key}: optimum", _tool(robot, last, "opt"), last.transfer.cell, "-."))
    why = "its 3-4-5 law collides" if collided else "the costliest clearance"
    title = f"{spec.name}: the stack when {tight.transfer.key} runs ({why}); later cases faint"
    return paths_figure(out / "pallet_3d.png", [*fixed, *placed], paths, title, extra=later)


def figures(out: Path, rows: Sequence[Mapping[str, Any]], spec: Any, plan: PalletPlan | None = None, robot: Any = None) -> list[Path]:
    """pallet_top.png (each case's place point, coloured by its cycle's transfer saving
    against 3-4-5, one panel per distinct layer arrangement), pallet_layers.png, and with a
    cell pallet_3d.png (:func:`figure_3d`)."""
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
    files = [save_figure(fig, out / "pallet_top.png"), _per_layer(out, rows, layers)]
    if plan is not None and robot is not None:
        three = figure_3d(out, plan, robot, spec)
        files += [] if three is None else [three]
    return files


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
