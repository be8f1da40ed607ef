"""The ``optimize`` job's report: results.json, the Table 16 layout (Markdown, CSV), Figures 19-26."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Any

import numpy as np

from jaxpallet.io.files import atomic_write
from jaxpallet.model.robot import JOINT_NAMES, Robot
from jaxpallet.model.task import Task
from jaxpallet.plan.api import results_document
from jaxpallet.report.paper import TABLE_16, is_paper_task
from jaxpallet.report.plotting import pyplot, save_figure

TABLE_COLUMNS = (
    "motion law",
    "total J",
    "dissipation J",
    "total waist",
    "total shoulder",
    "total elbow",
    "dissipation waist",
    "dissipation shoulder",
    "dissipation elbow",
    "total vs baseline %",
    "dissipation vs baseline %",
    "shared bus J",
    "regenerative J",
    "peak jerk rad/s³ (w, s, e)",
    "peak jerk / 3-4-5 (w, s, e)",
    "reducer torque / allowable",
    "feasible",
    "evaluations",
    "wall s",
)


def feasibility_cells(r: dict) -> list[str]:
    """The table's cells from a record's ``limits``: jerk ratio to 3-4-5 per joint, peak
    reducer torque over its allowable torque, and whether the robot can run the motion
    (else the limit it breaks first)."""
    lim = r.get("limits")
    if lim is None:  # a record written before limits were checked
        return ["", "", ""]
    jerk = ", ".join("-" if v is None else f"{v:.3g}" for v in lim["jerk_vs_345"])
    worst = lim["worst"]
    verdict = "yes" if lim["feasible"] else f"no: {worst['limit']} {worst['joint']} {worst['ratio']:.2f}x"
    return [jerk, f"{lim['reducer_ratio']:.2f}", verdict]


def headline(r: dict, accounting: str) -> float:
    """A record's energy in an accounting (``paper``: the total W_S), J."""
    return r["energy"]["sum"]["total"] if accounting == "paper" or "drive" not in r else r["drive"][accounting]


def reductions(records: list[dict], baseline: str, accounting: str = "paper") -> None:
    """Add ``reduction_vs_baseline`` (positive = saves energy) to every record: of the
    total in ``accounting`` and of the dissipation."""
    base = next((r for r in records if r["name"] == baseline), None)
    for r in records:
        if base is None:
            r["reduction_vs_baseline"] = None
            continue
        s, b = r["energy"]["sum"], base["energy"]["sum"]
        r["reduction_vs_baseline"] = {
            "baseline": baseline,
            "accounting": accounting,
            "total_pct": 100.0 * (1.0 - headline(r, accounting) / headline(base, accounting)),
            "dissipation_pct": 100.0 * (1.0 - s["dissipation"] / b["dissipation"]),
        }


def table16_rows(results: dict) -> list[list[str]]:
    """One row of cells per run, in the order of :data:`TABLE_COLUMNS`."""
    rows = []
    for r in results["trajectories"]:
        e, red = r["energy"], r.get("reduction_vs_baseline")
        pj = e["per_joint"]
        rows.append(
            [
                r["name"],
                f"{e['sum']['total']:.2f}",
                f"{e['sum']['dissipation']:.2f}",
                *(f"{v:.2f}" for v in pj["total"]),
                *(f"{v:.3f}" for v in pj["dissipation"]),
                "" if red is None else f"{red['total_pct']:+.1f}",
                "" if red is None else f"{red['dissipation_pct']:+.1f}",
                *((f"{r['drive']['shared_bus']:.2f}", f"{r['drive']['regenerative']:.2f}") if "drive" in r else ("", "")),
                ", ".join(f"{v:.3g}" for v in r["jerk"]["peak"]),
                *feasibility_cells(r),
                str(r.get("evaluations", "")),
                f"{r['time']['wall_s']:.1f}",
            ]
        )
    return rows


def table16_markdown(results: dict, paper_rows: bool = True) -> str:
    """The runs laid out as the paper's Table 16, then (with ``paper_rows``, for the
    paper's task only) the paper's own rows."""
    lines = ["| " + " | ".join(TABLE_COLUMNS) + " |", "|---|" + "---:|" * (len(TABLE_COLUMNS) - 1)]
    lines += ["| " + " | ".join(row) + " |" for row in table16_rows(results)]
    if not paper_rows:
        return "\n".join(lines)
    lines += [
        "",
        "Paper, Table 16 (J):",
        "",
        "| motion law | total | dissipation | total w, s, e | dissipation w, s, e |",
        "|---|---:|---:|---|---|",
    ]
    for law, (total, diss, pt, pd) in TABLE_16.items():
        lines.append(f"| {law} | {total} | {diss} | {', '.join(map(str, pt))} | {', '.join(map(str, pd))} |")
    return "\n".join(lines)


def table16_csv(results: dict) -> str:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(TABLE_COLUMNS)
    w.writerows(table16_rows(results))
    return buf.getvalue()


def write_all(
    out: Path, cfg: Any, robot: Robot, task: Task, outputs: list, baseline: str, figures: bool = True, accounting: str = "paper"
) -> dict:
    """Write results.json, table16.md, table16.csv and (optionally) the figures; returns
    the results document. Reductions are measured in ``accounting``."""
    records = [o.record for o in outputs]
    reductions(records, baseline, accounting)
    results = results_document(robot, task, records, baseline=baseline, accounting=accounting, cfg=cfg)
    paper_rows = is_paper_task(task)
    atomic_write(out / "results.json", json.dumps(results, indent=1, default=float))
    atomic_write(out / "table16.md", table16_markdown(results, paper_rows) + "\n")
    atomic_write(out / "table16.csv", table16_csv(results))
    if figures:
        write_figures(out / "figures", outputs)
    return results


# ----------------------------------------------------------------------------- figures

FIGURES = (
    # file, series key, y label, paper figure
    ("fig20_joint_angle.png", "q", "joint angle (rad)", 20),
    ("fig21_joint_velocity.png", "qd", "joint velocity (rad/s)", 21),
    ("fig22_joint_acceleration.png", "qdd", "joint acceleration (rad/s²)", 22),
    ("fig23_mechanical_power.png", "mechanical_power", "mechanical power (W)", 23),
    ("fig24_dissipation_power.png", "dissipation_power", "dissipation power (W)", 24),
    ("fig25_total_power.png", "total_power", "total power (W)", 25),
    ("fig26_jerk.png", "jerk", "jerk (rad/s³)", 26),
)


def write_figures(folder: Path, outputs: list) -> list[Path]:
    """PNG figures like the paper's Figures 19-26, each overlaying every run."""
    plt = pyplot()
    written = []
    fig = plt.figure(figsize=(7, 5.5))
    ax = fig.add_subplot(projection="3d")
    for o in outputs:
        xyz = o.series["tool"]
        ax.plot(xyz[:, 0], xyz[:, 1], xyz[:, 2], label=o.record["name"], lw=1.2)
    ax.set(xlabel="X (m)", ylabel="Y (m)", zlabel="Z (m)", title="Tool path (cf. paper Figure 19)")
    ax.legend(fontsize=8)
    written.append(save_figure(fig, folder / "fig19_tool_path.png"))
    for name, key, ylabel, number in FIGURES:
        bus = key == "total_power"  # Figure 25 gains the DC bus
        fig, axes = plt.subplots(4 if bus else 3, 1, figsize=(8, 10.5 if bus else 8), sharex=True)
        for o in outputs:
            y = o.series[key]
            for j, ax in enumerate(axes[:3]):
                ax.plot(o.series["t"], y[:, j], label=o.record["name"], lw=0.9)
            if bus and "bus_power" in o.series:
                axes[3].plot(o.series["t"], o.series["bus_power"], label=o.record["name"], lw=0.9)
        for j, ax in enumerate(axes[:3]):
            ax.set_ylabel(f"{JOINT_NAMES[j]}\n{ylabel}", fontsize=8)
            ax.grid(alpha=0.3)
        if bus:
            axes[3].set_ylabel("DC bus power (W)\nΣ (τ θ̇ + copper)", fontsize=8)
            axes[3].axhline(0.0, color="k", lw=0.6)
            axes[3].grid(alpha=0.3)
        axes[0].set_title(f"{ylabel.split(' (')[0].capitalize()} (cf. paper Figure {number})")
        axes[0].legend(fontsize=8)
        axes[-1].set_xlabel("time (s)")
        written.append(save_figure(fig, folder / name))
    searched = [o for o in outputs if o.record.get("history")]
    if searched:
        fig, ax = plt.subplots(figsize=(7, 4))
        for o in searched:
            h = np.array([np.nan if v is None else v for v in o.record["history"]], dtype=float)  # None: none within the limits yet
            ax.plot(np.arange(len(h)), h, label=o.record["name"])
        ax.set(xlabel="generation", ylabel="best total energy (J)", title="Search convergence")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        written.append(save_figure(fig, folder / "convergence.png"))
    return written
