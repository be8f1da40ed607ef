"""Model validation against measured motor torque and mechanical power (§2.4.2, Table 11).

Given the trajectory a robot ran (the 3-4-5 law of the task, or a Fourier result of an
``optimize`` run) and a time-stamped CSV of measured motor torque and mechanical power
per joint, this simulates the same motion, smooths the noisy measurement by a polynomial
fit in time (as the paper does for Figures 11-15; order ``validate.order``) and reports
per joint the mechanical energy of model and measurement and their difference, laid out
as Table 11, with overlay plots like Figures 12 and 15.

CSV columns: ``time_s``, ``torque_<joint>_Nm`` (motor side) and ``power_<joint>_W`` for
joint in waist, shoulder, elbow; time increasing, within [0, T].

The error is relative to the simulation, as in Table 11 (waist: (837.0672 − 776.6805) /
837.0672 = 7.214%); positive when the model predicts more energy than was measured.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import jax.numpy as jnp
import numpy as np

from jaxpallet import fourier as F
from jaxpallet._io import atomic_write_text, pyplot, save_figure
from jaxpallet.configs import as_plain
from jaxpallet.dynamics import joint_torques
from jaxpallet.energy_model import TimeGrid, energy, motor_torque, power
from jaxpallet.errors import ConfigError, DataFileError
from jaxpallet.measured import read_columns
from jaxpallet.robot import JOINT_NAMES, Robot, robot_from_config
from jaxpallet.task import Task, joint_boundary, task_from_config
from jaxpallet.trajectory import Motion, poly345

TORQUE = tuple(f"torque_{j}_Nm" for j in JOINT_NAMES)
POWER = tuple(f"power_{j}_W" for j in JOINT_NAMES)


def trajectory_function(robot: Robot, task: Task, spec: Any) -> Callable[[Any], Motion]:
    """The motion ``t -> Motion`` named by ``validate.trajectory``.

    ``poly345``: the 3-4-5 law of the task. ``{results: DIR, run: NAME}``: the Fourier run
    NAME of an ``optimize`` output folder DIR (its ``runs/<name>.json`` and ``.npz``).
    """
    q0, qf = joint_boundary(robot, task)
    T = task.duration
    if spec == "poly345":
        return lambda t: poly345(q0, qf, T, jnp.asarray(t))
    spec = as_plain(spec)
    if not isinstance(spec, Mapping) or "results" not in spec or "run" not in spec:
        raise ConfigError(f"validate.trajectory = {spec!r} must be poly345 or {{results: <optimize output folder>, run: <run name>}}")
    from jaxpallet.optimize import run_slug

    slug = run_slug(str(spec["run"]))
    folder = Path(str(spec["results"])) / "runs"
    record_path, z_path = folder / f"{slug}.json", folder / f"{slug}.npz"
    if not record_path.exists() or not z_path.exists():
        raise DataFileError(f"{folder}: no run named {spec['run']!r} ({record_path.name} and {z_path.name})")
    record = json.loads(record_path.read_text())["record"]
    if record["law"] == "poly345":
        return lambda t: poly345(q0, qf, T, jnp.asarray(t))
    M = int(record["M"])
    family = F.make_family(M, float(T))
    z = jnp.asarray(np.load(z_path)["z"]).reshape(3, -1)[:, : F.n_free(M)]
    c = F.coefficients(family, z, q0[:3], qf[:3])

    def motion(t):
        t = jnp.asarray(t)
        q, qd, qdd, jerk = F.evaluate_at(family, c, t)
        w = poly345(q0[3:], qf[3:], T, t)
        cat = lambda a, b: jnp.concatenate([a, b], axis=-1)
        return Motion(q=cat(q, w.q), qd=cat(qd, w.qd), qdd=cat(qdd, w.qdd), jerk=cat(jerk, w.jerk))

    return motion


def model_signals(robot: Robot, m: Motion, payload: float) -> tuple[np.ndarray, np.ndarray]:
    """Motor torque (N·m) and mechanical power (W) of joints 1-3, each (n, 3)."""
    import jax

    tau = jax.vmap(lambda a, b, c: joint_torques(robot, a, b, c, payload=payload)["total"])(m.q[:, :3], m.qd[:, :3], m.qdd[:, :3])
    p = power(robot, m.q[:, :3], m.qd[:, :3], m.qdd[:, :3], payload=payload)
    return np.asarray(motor_torque(robot, tau)), np.asarray(p.mechanical)


def polynomial_smooth(t: np.ndarray, y: np.ndarray, order: int) -> np.polynomial.Polynomial:
    """The least-squares polynomial of ``order`` through (t, y), on a scaled domain."""
    return np.polynomial.Polynomial.fit(t, y, order)


def validate(robot: Robot, task: Task, motion: Callable[[Any], Motion], data: Mapping[str, np.ndarray], order: int) -> dict[str, Any]:
    """Compare model and (smoothed) measurement: energies, torque and power fits."""
    t = data["time_s"]
    T = float(task.duration)
    if t[0] < -1e-9 or t[-1] > T + 1e-9:
        raise DataFileError(f"column 'time_s' runs from {t[0]:g} to {t[-1]:g} s, outside the task's [0, {T:g}] s")
    payload = float(task.payload)
    grid = TimeGrid.midpoint(T, 1000)
    m_grid = motion(grid.t)
    e_model = np.asarray(energy(robot, grid, m_grid.q, m_grid.qd, m_grid.qdd, payload=payload).mechanical)
    tau_model_t, _ = model_signals(robot, motion(t), payload)
    tau_model_g, p_model_g = model_signals(robot, m_grid, payload)
    # The measurement, smoothed, integrated on the model's grid over the span it covers.
    span = TimeGrid.midpoint(t[-1] - t[0], 1000)
    ts = span.t + t[0]
    rows = []
    fits: dict[str, Any] = {"grid_t": np.asarray(grid.t), "t": t}
    for j, name in enumerate(JOINT_NAMES):
        power_fit = polynomial_smooth(t, data[POWER[j]], order)
        torque_fit = polynomial_smooth(t, data[TORQUE[j]], order)
        e_measured = float(np.asarray(span.weights) @ np.abs(power_fit(ts)))
        e_raw = float(np.trapezoid(np.abs(data[POWER[j]]), t))
        tau_err = torque_fit(t) - tau_model_t[:, j]
        rows.append(
            {
                "joint": name,
                "simulation_J": float(e_model[j]),
                "experimental_J": e_measured,
                "experimental_raw_J": e_raw,
                "error_pct": 100.0 * (float(e_model[j]) - e_measured) / float(e_model[j]),
                "torque_rms_error_Nm": float(np.sqrt(np.mean(tau_err**2))),
                "torque_peak_Nm": float(np.max(np.abs(tau_model_t[:, j]))),
            }
        )
        fits[name] = {
            "torque_fit": torque_fit(np.asarray(grid.t)),
            "power_fit": power_fit(np.asarray(grid.t)),
            "torque_model": tau_model_g[:, j],
            "power_model": p_model_g[:, j],
            "torque_raw": data[TORQUE[j]],
            "power_raw": data[POWER[j]],
        }
    sim, exp = sum(r["simulation_J"] for r in rows), sum(r["experimental_J"] for r in rows)
    total = {"simulation_J": sim, "experimental_J": exp, "error_pct": 100.0 * (sim - exp) / sim}
    return {"order": order, "joints": rows, "total": total, "series": fits}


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


def plot(folder: Path, result: Mapping[str, Any]) -> list[Path]:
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


def run(cfg: Any) -> dict[str, Any]:
    """The ``validate`` job."""
    from jaxpallet.optimize import output_directory

    robot = robot_from_config(cfg.robot)
    task = task_from_config(cfg.task)
    vcfg = cfg.validate
    order = int(vcfg.order)
    if not 1 <= order <= 30:
        raise ConfigError(f"validate.order = {order} must be in [1, 30]")
    path = Path(str(vcfg.data))
    data = read_columns(path, ("time_s", *TORQUE, *POWER), min_rows=order + 2, increasing="time_s")
    try:
        result = validate(robot, task, trajectory_function(robot, task, vcfg.trajectory), data, order)
    except DataFileError as exc:
        raise DataFileError(f"{path}: {exc}") from None
    out = output_directory(cfg)
    out.mkdir(parents=True, exist_ok=True)
    doc = {k: v for k, v in result.items() if k != "series"} | {"data": str(path)}
    atomic_write_text(out / "validation.json", json.dumps(doc, indent=1))
    atomic_write_text(out / "table11.md", table11(result) + "\n")
    plot(out, result)
    print(f"validation of the model against {path} (polynomial order {order})")
    print(table11(result))
    for r in result["joints"]:
        print(f"  {r['joint']}: torque RMS error {r['torque_rms_error_Nm']:.3g} N·m (peak {r['torque_peak_Nm']:.3g} N·m)")
    print(f"wrote {out / 'validation.json'}, {out / 'table11.md'} and the figures")
    return doc
