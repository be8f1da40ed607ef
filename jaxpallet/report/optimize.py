"""The ``optimize`` job's report: results.json, the Table 16 layout (Markdown, CSV), the
short table the terminal shows, Figures 19-26.

Sign convention, in every table: a change against a baseline is signed, negative when the
motion needs less energy (``−16.8%``). results.json's ``reduction_vs_baseline`` keeps its
own documented sign (positive = saves energy).
"""

from __future__ import annotations

import csv
import dataclasses
import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from jaxpallet.io.files import atomic_write
from jaxpallet.model.robot import JOINT_NAMES, Robot
from jaxpallet.model.task import Task
from jaxpallet.plan.api import Result, write_results
from jaxpallet.records import Reduction, RunRecord
from jaxpallet.report.geometry import paths_figure
from jaxpallet.report.paper import TABLE_16, is_paper_task
from jaxpallet.report.plotting import pyplot, save_figure
from jaxpallet.spec import plain

FULL_COLUMNS = (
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
    "gap to best known %",
    "evaluations",
    "wall s",
)
"""table16.md and table16.csv: everything, one column per quantity."""

SHORT_COLUMNS = ("motion law", "total J", "vs base", "dissip. J", "bus J", "gap", "jerk/345", "reducer", "feasible", "wall s")
"""The table the terminal shows (at most 120 characters a row)."""


def change(r: RunRecord) -> tuple[float, float] | None:
    """The signed change of the total and the dissipation against the baseline, %
    (negative: less energy), or None without a baseline."""
    red = r.reduction
    return None if red is None else (0.0 - red.total_pct, 0.0 - red.dissipation_pct)


def verdict(r: RunRecord) -> str:
    """``yes``, or ``no: <limit> <joint> <ratio>x``."""
    worst = r.limits.worst
    return "yes" if r.feasible else f"no: {worst.limit} {worst.joint} {worst.ratio:.2f}x"


def _gap(r: RunRecord) -> str:
    return "" if r.gap is None else f"{r.gap.gap_pct:+.2f}%"


def full_row(r: RunRecord) -> list[str]:
    """One row of :data:`FULL_COLUMNS`."""
    e, pj, c = r.energy.sum, r.energy, change(r)
    jerk = ", ".join("-" if v is None else f"{v:.3g}" for v in r.limits.jerk_vs_345)
    return [
        r.name,
        f"{e['total']:.2f}",
        f"{e['dissipation']:.2f}",
        *(f"{v:.2f}" for v in np.asarray(pj.total)),
        *(f"{v:.3f}" for v in np.asarray(pj.dissipation)),
        "" if c is None else f"{c[0]:+.1f}",
        "" if c is None else f"{c[1]:+.1f}",
        f"{float(r.drive.shared_bus):.2f}",
        f"{float(r.drive.regenerative):.2f}",
        ", ".join(f"{v:.3g}" for v in r.jerk.peak),
        jerk,
        f"{r.limits.reducer_ratio:.2f}",
        verdict(r),
        _gap(r),
        str(r.search_info.evaluations if r.search_info else 1),
        f"{r.time.wall_s:.1f}",
    ]


def short_row(r: RunRecord) -> list[str]:
    """One row of :data:`SHORT_COLUMNS`."""
    c = change(r)
    jerk = max((v for v in r.limits.jerk_vs_345 if v is not None), default=0.0)
    return [
        r.name,
        f"{r.total:.2f}",
        "" if c is None else f"{c[0]:+.1f}%",
        f"{r.energy.sum['dissipation']:.2f}",
        f"{float(r.drive.shared_bus):.2f}",
        _gap(r),
        f"{jerk:.3g}",
        f"{r.limits.reducer_ratio:.2f}",
        "yes" if r.feasible else f"no: {r.limits.worst.limit}",
        f"{r.time.wall_s:.1f}",
    ]


def markdown(columns: Sequence[str], rows: list[list[str]]) -> str:
    """A Markdown table, the first column left-aligned, the others right-aligned."""
    lines = ["| " + " | ".join(columns) + " |", "|---|" + "---:|" * (len(columns) - 1)]
    return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in rows])


def paper_rows() -> str:
    """The paper's own rows of Table 16 (J)."""
    lines = [
        "Paper, Table 16 (J):",
        "",
        "| motion law | total | dissipation | total w, s, e | dissipation w, s, e |",
        "|---|---:|---:|---|---|",
    ]
    for law, (total, diss, pt, pd) in TABLE_16.items():
        lines.append(f"| {law} | {total} | {diss} | {', '.join(map(str, pt))} | {', '.join(map(str, pd))} |")
    return "\n".join(lines)


def table16_markdown(records: list[RunRecord], with_paper: bool = True) -> str:
    """The runs laid out as the paper's Table 16 (every column), then (with
    ``with_paper``, for the paper's task only) the paper's own rows."""
    table = markdown(FULL_COLUMNS, [full_row(r) for r in records])
    return table if not with_paper else f"{table}\n\n{paper_rows()}"


def short_table(records: list[RunRecord], baseline: str) -> str:
    """The table the terminal shows: one short row per run ("vs base": the signed change of
    the total against ``baseline``; "gap": against the best-known energy of the same
    problem; "jerk/345": the largest peak jerk over the 3-4-5 law's)."""
    return markdown(SHORT_COLUMNS, [short_row(r) for r in records]) + f"\n(vs base: against {baseline}, negative = less energy)"


def table16_csv(records: list[RunRecord]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(FULL_COLUMNS)
    w.writerows(full_row(r) for r in records)
    return buf.getvalue()


def reductions(records: list[RunRecord], baseline: str, accounting: str = "paper") -> list[RunRecord]:
    """Every record with its :class:`~jaxpallet.records.Reduction` against the run named
    ``baseline``: of the total in ``accounting`` and of the dissipation."""
    base = next((r for r in records if r.name == baseline), None)
    if base is None:
        return list(records)
    d0 = base.energy.sum["dissipation"]
    return [
        dataclasses.replace(
            r,
            reduction=Reduction(
                baseline=baseline,
                accounting=accounting,
                total_pct=100.0 * (1.0 - r.headline(accounting) / base.headline(accounting)),
                dissipation_pct=100.0 * (1.0 - r.energy.sum["dissipation"] / d0),
            ),
        )
        for r in records
    ]


def write_all(
    out: Path, cfg: Any, robot: Robot, task: Task, results: list[Result], baseline: str, figures: bool = True, accounting: str = "paper"
) -> list[RunRecord]:
    """Write results.json, table16.md, table16.csv and (optionally) the figures; returns
    the records with their reductions (measured in ``accounting``)."""
    records = reductions([r.record for r in results], baseline, accounting)
    write_results(out, robot, task, records, baseline=baseline, accounting=accounting, config=plain(cfg))
    atomic_write(out / "table16.md", table16_markdown(records, is_paper_task(task)) + "\n")
    atomic_write(out / "table16.csv", table16_csv(records))
    if figures:
        write_figures(out / "figures", results)
    return records


# ----------------------------------------------------------------------------- figures

FIGURES = (
    # file, series field, y label, paper figure
    ("fig20_joint_angle.png", "q", "joint angle (rad)", 20),
    ("fig21_joint_velocity.png", "qd", "joint velocity (rad/s)", 21),
    ("fig22_joint_acceleration.png", "qdd", "joint acceleration (rad/s²)", 22),
    ("fig23_mechanical_power.png", "mechanical_power", "mechanical power (W)", 23),
    ("fig24_dissipation_power.png", "dissipation_power", "dissipation power (W)", 24),
    ("fig25_total_power.png", "total_power", "total power (W)", 25),
    ("fig26_jerk.png", "jerk", "jerk (rad/s³)", 26),
)


def _tool_path(folder: Path, series: dict, cells: dict) -> Path:
    """Figure 19: the tool paths; where a run has a cell, its obstacles drawn and each
    path's closest approach marked (:func:`~jaxpallet.report.geometry.paths_figure`)."""
    cell = next((c for c in cells.values() if c is not None and c.obstacles), None)
    if cell is not None:
        paths = [(name, s.tool, cells[name], "-") for name, s in series.items()]
        return paths_figure(folder / "fig19_tool_path.png", cell.obstacles, paths, "Tool path and the cell (cf. paper Figure 19)")
    plt = pyplot()
    fig = plt.figure(figsize=(7, 5.5))
    ax = fig.add_subplot(projection="3d")
    for name, s in series.items():
        ax.plot(s.tool[:, 0], s.tool[:, 1], s.tool[:, 2], label=name, lw=1.2)
    ax.set(xlabel="X (m)", ylabel="Y (m)", zlabel="Z (m)", title="Tool path (cf. paper Figure 19)")
    ax.legend(fontsize=8)
    return save_figure(fig, folder / "fig19_tool_path.png")


def _time_series(folder: Path, series: dict, file: str, key: str, ylabel: str, number: int) -> Path:
    plt = pyplot()
    bus = key == "total_power"  # Figure 25 gains the DC bus
    fig, axes = plt.subplots(4 if bus else 3, 1, figsize=(8, 10.5 if bus else 8), sharex=True)
    for name, s in series.items():
        for j, ax in enumerate(axes[:3]):
            ax.plot(s.t, getattr(s, key)[:, j], label=name, lw=0.9)
        if bus:
            axes[3].plot(s.t, s.bus_power, label=name, lw=0.9)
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
    return save_figure(fig, folder / file)


def _convergence(folder: Path, results: list[Result]) -> Path | None:
    searched = [r for r in results if r.history]
    if not searched:
        return None
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    for r in searched:
        h = np.array([np.nan if v is None else v for v in r.history], dtype=float)  # None: none within the limits yet
        ax.plot(np.arange(len(h)), h, label=r.name)
    ax.set(xlabel="generation", ylabel="best total energy (J)", title="Search convergence")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, folder / "convergence.png")


def write_figures(folder: Path, results: list[Result]) -> list[Path]:
    """PNG figures like the paper's Figures 19-26, each overlaying every run, and the
    evolutionary searches' convergence."""
    series = {r.name: r.series for r in results}
    written = [_tool_path(folder, series, {r.name: r.plan.cell for r in results})]
    written += [_time_series(folder, series, *figure) for figure in FIGURES]
    convergence = _convergence(folder, results)
    return written + ([convergence] if convergence else [])
