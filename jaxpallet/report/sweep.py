"""The sweep's report: gather per-order records into series, summarise them, the table
(Markdown, CSV) and Figure 18 redrawn."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from jaxpallet.errors import DataFileError
from jaxpallet.io.files import atomic_write
from jaxpallet.io.stores import SweepStore
from jaxpallet.records import SweepRecord
from jaxpallet.report.paper import FIGURE_18_MINIMUM
from jaxpallet.report.plotting import pyplot, save_figure
from jaxpallet.studies.sweep import RESULTS_FILE, clock


def series_name(record: SweepRecord) -> str:
    """A sweep's label: its search preset, whether orders were warm-started, and whether
    it searched under limits."""
    spec = record.run.limits.spec
    limited = any(spec.get(k) for k in ("speed", "torque", "rms", "jerk", "jerk_vs_345"))
    starts = "warm" if record.sweep_warm_starts else "cold"
    return f"{(record.run.search or {}).get('name', '')} ({starts} starts{', under limits' if limited else ''})"


def gather(paths: Iterable[Path]) -> dict[str, list[SweepRecord]]:
    """All per-order records under the given files or folders, by series; within a series
    the best record of each order."""
    series: dict[str, dict[int, SweepRecord]] = {}
    files: list[Path] = []
    for p in map(Path, paths):
        if p.is_file():
            files.append(p)
        elif p.is_dir():
            files.extend(sorted(p.rglob(RESULTS_FILE)))
        else:
            raise DataFileError(f"{p}: no such file or folder")
    if not files:
        raise DataFileError(f"no {RESULTS_FILE} under {', '.join(map(str, paths))}")
    for f in files:
        for M, rec in SweepStore(f).load(repair=False).items():
            name = series_name(rec)
            old = series.setdefault(name, {}).get(M)
            if old is None or rec.total < old.total:
                series[name][M] = rec
    return {name: [recs[M] for M in sorted(recs)] for name, recs in series.items()}


def summarise(records: Sequence[SweepRecord], e345: float) -> dict[str, Any]:
    """Minimum, monotonicity, gaps to the best known, evaluations and time of one series
    of records."""
    totals = np.array([r.total for r in records])
    Ms = [r.M for r in records]
    rises = np.diff(totals) / totals[:-1]
    i = int(np.argmin(totals))
    compile_s = sum(r.run.time.compile_s for r in records)
    wall_s = sum(r.run.time.wall_s for r in records)
    gaps = [(r.run.gap.gap_pct, r.M) for r in records if r.run.gap is not None]
    return {
        "orders": len(records),
        "first": Ms[0],
        "last": Ms[-1],
        "min_energy": float(totals[i]),
        "min_at": Ms[i],
        "min_reduction_pct": 100 * (1 - totals[i] / e345),
        "largest_rise_rel": float(rises.max()) if len(rises) else 0.0,
        "non_increasing": bool(np.all(rises <= 1e-6)) if len(rises) else True,
        "energy_345": e345,
        "wall_s": wall_s,
        "compile_s": compile_s,
        "compile_share": compile_s / wall_s if wall_s else 0.0,
        "evaluations": int(sum(r.run.search_info.evaluations for r in records if r.run.search_info)),
        "orders_with_best_known": len(gaps),
        "worst_gap_pct": max(gaps)[0] if gaps else None,
        "worst_gap_at": max(gaps)[1] if gaps else None,
    }


def summary_text(s: Mapping[str, Any]) -> str:
    """:func:`summarise` as one paragraph."""
    held, worst = s["orders_with_best_known"], s["worst_gap_pct"]
    gap = "" if worst is None else f"; worst gap to the best known {worst:+.3f}% (M = {s['worst_gap_at']}, of {held} orders held)"
    return (
        f"\n{s['orders']} orders, M = {s['first']}..{s['last']}: minimum {s['min_energy']:.3f} J at M = {s['min_at']}{gap} "
        f"({s['min_reduction_pct']:.1f}% below 3-4-5, {s['energy_345']:.2f} J); non-increasing: {s['non_increasing']} "
        f"(largest rise {s['largest_rise_rel']:.2e} relative); {s['evaluations']} evaluations; wall {clock(s['wall_s'])}, "
        f"of which compiling {100 * s['compile_share']:.1f}%"
    )


TABLE_ORDERS = (3, 4, 5, 6, 8, 10, 12, 16, 20, 30, 50, 100, 150, 200, 300, 400, 500, 600)


def _cell(r: SweepRecord | None) -> str:
    if r is None:
        return ""
    return f"{r.total:.2f}" + ("" if r.run.gap is None else f" ({r.run.gap.gap_pct:+.2f}%)")


def table(series: Mapping[str, Sequence[SweepRecord]], orders: Sequence[int] = TABLE_ORDERS) -> str:
    """Markdown: total energy per order (columns: series; in brackets the gap to the
    best-known energy of that order, where the table holds it)."""
    names = list(series)
    by = {n: {r.M: r for r in recs} for n, recs in series.items()}
    present = sorted({M for n in names for M in by[n]})
    shown = [M for M in present if M in orders] or present[:20]
    lines = ["| M | " + " | ".join(f"{n}: total J (gap)" for n in names) + " |", "|---:|" + "---:|" * len(names)]
    for M in shown:
        lines.append(f"| {M} | " + " | ".join(_cell(by[n].get(M)) for n in names) + " |")
    return "\n".join(lines)


CSV_HEADER = (
    "series,M,total_J,dissipation_J,mechanical_J,copper_J,friction_J,peak_jerk_max,rms_jerk_max,evaluations,wall_s,compile_s,"
    "feasible,best_known_J,gap_pct"
)


def write_csv(path: Path, series: Mapping[str, Sequence[SweepRecord]]) -> None:
    """One row per series and order: energies, peak and RMS jerk, evaluations, times,
    feasibility, the best-known energy and the gap to it (empty where not held)."""
    rows = [CSV_HEADER]
    for name, recs in series.items():
        for r in recs:
            s, run = r.run.energy.sum, r.run
            gap = ("", "") if run.gap is None else (f"{run.gap.best_known_J:.6f}", f"{run.gap.gap_pct:.6f}")
            evaluations = run.search_info.evaluations if run.search_info else 0
            rows.append(
                f'"{name}",{r.M},{s["total"]:.6f},{s["dissipation"]:.6f},{s["mechanical"]:.6f},{s["copper"]:.6f},'
                f"{s['friction']:.6f},{max(run.jerk.peak):.6g},{max(run.jerk.rms):.6g},{evaluations},"
                f"{run.time.wall_s:.3f},{run.time.compile_s:.3f},{str(run.feasible).lower()},{gap[0]},{gap[1]}"
            )
    atomic_write(path, "\n".join(rows) + "\n")


def figure18(path: Path, series: Mapping[str, Sequence[SweepRecord]], e345: float | None) -> Path:
    """Figure 18 redrawn: total energy (with the best-known energies of the orders the
    table holds marked), dissipation and peak jerk against M."""
    plt = pyplot()

    fig, axes = plt.subplots(3, 1, figsize=(8, 9.5), sharex=True)
    for name, recs in series.items():
        M = [r.M for r in recs]
        (line,) = axes[0].plot(M, [r.total for r in recs], lw=1.2, label=name)
        held = [(r.M, r.run.gap.best_known_J) for r in recs if r.run.gap is not None]
        if held:  # the best-known energies of the orders the table holds, in the series' colour
            axes[0].plot(*zip(*held, strict=True), "o", mfc="none", ms=5, color=line.get_color(), label=f"best known ({name})")
        axes[1].plot(M, [r.run.energy.sum["dissipation"] for r in recs], lw=1.2, label=name)
        axes[2].semilogy(M, [max(r.run.jerk.peak) for r in recs], lw=1.0, label=name)
    if e345 is not None:
        axes[0].axhline(e345, color="k", ls="--", lw=1, label=f"3-4-5 ({e345:.1f} J)")
    axes[0].plot(*FIGURE_18_MINIMUM, "kx", ms=8, label=f"paper's GA minimum ({FIGURE_18_MINIMUM[1]} J at M = {FIGURE_18_MINIMUM[0]})")
    axes[0].set(ylabel="total energy W_S (J)", title="Energy against truncation order (cf. paper Figure 18)")
    axes[1].set(ylabel="dissipation energy (J)")
    axes[2].set(ylabel="peak |jerk| over joints (rad/s³)", xlabel="truncation order M")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    return save_figure(fig, path)


def write_report(out: Path, series: Mapping[str, Sequence[SweepRecord]], e345: float | None) -> None:
    """sweep_table.md, sweep_table.csv and figure18.png in ``out``."""
    atomic_write(out / "sweep_table.md", table(series) + "\n")
    write_csv(out / "sweep_table.csv", series)
    figure18(out / "figure18.png", series, e345)
