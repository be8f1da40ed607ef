"""The sweep's report: gather per-order records into series, summarise them, the table
(Markdown, CSV) and Figure 18 redrawn."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from jaxpallet.errors import DataFileError
from jaxpallet.io.files import atomic_write
from jaxpallet.io.records import SweepStore
from jaxpallet.plan.sweep import RESULTS_FILE, clock
from jaxpallet.report.paper import FIGURE_18_MINIMUM
from jaxpallet.report.plotting import pyplot, save_figure


def series_name(record: Mapping[str, Any]) -> str:
    """A sweep's label: its search preset and whether orders were warm-started."""
    return f"{record['search']} ({'warm' if record['sweep_warm_starts'] else 'cold'} starts)"


def gather(paths: Iterable[Path]) -> dict[str, list[dict]]:
    """All per-order records under the given files or folders, by series; within a series
    the best record of each order."""
    series: dict[str, dict[int, dict]] = {}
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
            if old is None or rec["energy"]["sum"]["total"] < old["energy"]["sum"]["total"]:
                series[name][M] = rec
    return {name: [recs[M] for M in sorted(recs)] for name, recs in series.items()}


def summarise(records: Sequence[Mapping[str, Any]], e345: float) -> dict[str, Any]:
    """Minimum, monotonicity, evaluations and time of one series of records."""
    totals = np.array([r["energy"]["sum"]["total"] for r in records])
    Ms = [r["M"] for r in records]
    rises = np.diff(totals) / totals[:-1]
    i = int(np.argmin(totals))
    compile_s = sum(r["time"]["compile_s"] for r in records)
    wall_s = sum(r["time"]["wall_s"] for r in records)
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
        "evaluations": int(sum(r["evaluations"] for r in records)),
    }


def summary_text(s: Mapping[str, Any]) -> str:
    """:func:`summarise` as one paragraph."""
    return (
        f"\n{s['orders']} orders, M = {s['first']}..{s['last']}: minimum {s['min_energy']:.3f} J at M = {s['min_at']} "
        f"({s['min_reduction_pct']:.1f}% below 3-4-5, {s['energy_345']:.2f} J); non-increasing: {s['non_increasing']} "
        f"(largest rise {s['largest_rise_rel']:.2e} relative); {s['evaluations']} evaluations; wall {clock(s['wall_s'])}, "
        f"of which compiling {100 * s['compile_share']:.1f}%"
    )


TABLE_ORDERS = (3, 4, 5, 6, 8, 10, 12, 16, 20, 30, 50, 100, 150, 200, 300, 400, 500, 600)


def table(series: Mapping[str, Sequence[Mapping[str, Any]]], orders: Sequence[int] = TABLE_ORDERS) -> str:
    """Markdown: total energy per order (columns: series), then each series' summary."""
    names = list(series)
    by = {n: {r["M"]: r for r in recs} for n, recs in series.items()}
    present = sorted({M for n in names for M in by[n]})
    shown = [M for M in present if M in orders] or present[:20]
    lines = ["| M | " + " | ".join(f"{n}: total J" for n in names) + " |", "|---:|" + "---:|" * len(names)]
    for M in shown:
        cells = [f"{by[n][M]['energy']['sum']['total']:.2f}" if M in by[n] else "" for n in names]
        lines.append(f"| {M} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_csv(path: Path, series: Mapping[str, Sequence[Mapping[str, Any]]]) -> None:
    """One row per series and order: energies, peak and RMS jerk, evaluations, times."""
    rows = ["series,M,total_J,dissipation_J,mechanical_J,copper_J,friction_J,peak_jerk_max,rms_jerk_max,evaluations,wall_s,compile_s"]
    for name, recs in series.items():
        for r in recs:
            s = r["energy"]["sum"]
            rows.append(
                f'"{name}",{r["M"]},{s["total"]:.6f},{s["dissipation"]:.6f},{s["mechanical"]:.6f},{s["copper"]:.6f},'
                f"{s['friction']:.6f},{max(r['jerk']['peak']):.6g},{max(r['jerk']['rms']):.6g},{r['evaluations']},"
                f"{r['time']['wall_s']:.3f},{r['time']['compile_s']:.3f}"
            )
    atomic_write(path, "\n".join(rows) + "\n")


def figure18(path: Path, series: Mapping[str, Sequence[Mapping[str, Any]]], e345: float | None) -> Path:
    """Figure 18 redrawn: total energy, dissipation and peak jerk against M."""
    plt = pyplot()

    fig, axes = plt.subplots(3, 1, figsize=(8, 9.5), sharex=True)
    for name, recs in series.items():
        M = [r["M"] for r in recs]
        axes[0].plot(M, [r["energy"]["sum"]["total"] for r in recs], lw=1.2, label=name)
        axes[1].plot(M, [r["energy"]["sum"]["dissipation"] for r in recs], lw=1.2, label=name)
        axes[2].semilogy(M, [max(r["jerk"]["peak"]) for r in recs], lw=1.0, label=name)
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


def write_report(out: Path, series: Mapping[str, Sequence[Mapping[str, Any]]], e345: float | None) -> None:
    """sweep_table.md, sweep_table.csv and figure18.png in ``out``."""
    atomic_write(out / "sweep_table.md", table(series) + "\n")
    write_csv(out / "sweep_table.csv", series)
    figure18(out / "figure18.png", series, e345)
