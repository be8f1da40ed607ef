"""Reports of the fitting jobs: calibration tables, the friction fit (Figures 5-7), the
validation table (Table 11) and overlays (Figures 12, 15)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from jaxpallet.fit.calibrate import CalibrationResult
from jaxpallet.fit.identify import Identification, Measurement, friction_curve
from jaxpallet.model.robot import JOINT_NAMES, Robot
from jaxpallet.report.plotting import pyplot, save_figure


def format_table(result: CalibrationResult) -> str:
    """A Markdown table: paper vs model per joint and quantity, with % error."""
    lines = [
        "| joint | quantity | paper J | model J | error % | weight |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for row in result.rows():
        lines.append(
            f"| {row['joint']} | {row['quantity']} | {row['paper']:.3f} | {row['model']:.3f} | "
            f"{row['error_pct']:+.2f} | {row['weight']:g} |"
        )
    return "\n".join(lines)


def format_values(result: CalibrationResult) -> str:
    """A Markdown table of the fitted parameters, their bounds and priors."""
    lines = ["| parameter | value | unit | bounds | prior |", "|---|---:|---|---|---|"]
    for u in result.unknowns:
        prior = f"{u.prior_mean:g} ± {u.prior_std:g}" if u.prior_std else "none"
        lines.append(f"| {u.name} | {result.values[u.name]:.6g} | {u.unit} | [{u.lower:g}, {u.upper:g}] | {prior} |")
    return "\n".join(lines)


def plot_fit(path: Path, robot: Robot, result: Identification, m: Measurement, reference: np.ndarray | None) -> Path:
    """Measured friction against speed with the identified and configured curves (Figures 5-7)."""
    plt = pyplot()

    j = JOINT_NAMES.index(result.joint)
    v = np.linspace(0.0, float(m.speed.max()) * 1.05, 400)
    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.plot(np.rad2deg(m.speed), m.friction, "o", ms=4, label=f"measured ({m.method})")
    ax.plot(np.rad2deg(v), np.asarray(friction_curve(robot, j, result.params, v)), "-", label="identified")
    if reference is not None:
        ax.plot(np.rad2deg(v), np.asarray(friction_curve(robot, j, reference, v)), "--", lw=1, label="robot config (Tables 2-4)")
    ax.set(
        xlabel="joint speed (°/s)",
        ylabel="friction torque, motor side (N·m)",
        title=f"{result.joint} friction (cf. paper Figures 5-7)",
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def table11(result: Mapping[str, Any]) -> str:
    """Markdown in the layout of Table 11 (mechanical energy of the joints, J)."""
    rows = result["joints"]
    head = "| comparison object | " + " | ".join(f"{r['joint']} joint" for r in rows) + " | total mechanical energy |"
    lines = [head, "|---|" + "---:|" * (len(rows) + 1)]
    for key, label, fmt in (
        ("simulation_J", "Simulation", "{:.4f}"),
        ("experimental_J", "Experimental", "{:.4f}"),
        ("error_pct", "Error (%)", "{:+.4f}"),
    ):
        cells = [fmt.format(r[key]) for r in rows] + [fmt.format(result["total"][key])]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def plot_validation(folder: Path, result: Mapping[str, Any]) -> list[Path]:
    """Model against (smoothed) measurement: motor torque and mechanical power (Figures 12, 15)."""
    plt = pyplot()

    s = result["series"]
    out = []
    for kind, ylabel, name, number in (
        ("torque", "motor torque (N·m)", "fig12_motor_torque.png", 12),
        ("power", "mechanical power (W)", "fig15_mechanical_power.png", 15),
    ):
        fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
        for ax, joint in zip(axes, JOINT_NAMES, strict=True):
            d = s[joint]
            ax.plot(s["t"], d[f"{kind}_raw"], ".", ms=2, alpha=0.35, label="measured")
            ax.plot(s["grid_t"], d[f"{kind}_fit"], "-", lw=1.4, label=f"measured, polynomial fit (order {result['order']})")
            ax.plot(s["grid_t"], d[f"{kind}_model"], "--", lw=1.4, label="model")
            ax.set_ylabel(f"{joint}\n{ylabel}", fontsize=8)
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=8)
        axes[0].set_title(f"{ylabel.split(' (')[0].capitalize()}: model against measurement (cf. paper Figure {number})")
        axes[-1].set_xlabel("time (s)")
        out.append(save_figure(fig, folder / name))
    return out
