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

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet.errors import ConfigError, DataFileError
from jaxpallet.io.stores import RunStore
from jaxpallet.model.dynamics import joint_torques
from jaxpallet.model.energy import energy, motor_torque, power
from jaxpallet.model.limits import LimitsSpec
from jaxpallet.model.robot import JOINT_NAMES, Robot
from jaxpallet.model.task import Task, joint_boundary
from jaxpallet.motion.fourier import coefficients, make_family
from jaxpallet.motion.grid import TimeGrid
from jaxpallet.motion.polynomial import polynomial
from jaxpallet.motion.sampled import Motion
from jaxpallet.motion.synthesis import evaluate_at, with_wrist
from jaxpallet.spec import plain

TORQUE = tuple(f"torque_{j}_Nm" for j in JOINT_NAMES)
POWER = tuple(f"power_{j}_W" for j in JOINT_NAMES)


def trajectory_function(robot: Robot, task: Task, spec: Any) -> Callable[[Any], Motion]:
    """The motion ``t -> Motion`` named by ``validate.trajectory``.

    ``poly345`` or ``poly4567``: that law of the task. ``{results: DIR, run: NAME}``: the run
    NAME of an ``optimize`` output folder DIR (its ``runs/<name>.json`` and ``.npz``).
    """
    q0, qf = joint_boundary(robot, task)
    T = task.duration
    if spec in ("poly345", "poly4567"):
        return lambda t: polynomial(spec, q0, qf, T, jnp.asarray(t))
    spec = plain(spec)
    if not isinstance(spec, Mapping) or "results" not in spec or "run" not in spec:
        raise ConfigError(f"validate.trajectory = {spec!r} must be poly345 or {{results: <optimize output folder>, run: <run name>}}")
    name = str(spec["run"])
    store = RunStore(Path(str(spec["results"])))
    record_path, z_path = store.paths(name)
    found = store.load(name, with_z=False)
    if found is None:
        raise DataFileError(f"{store.folder}: no run named {name!r} ({record_path.name})")
    record = found[0]
    if record.law != "fourier":
        return lambda t: polynomial(record.law, q0, qf, T, jnp.asarray(t))
    found = store.load(name)
    if found is None:
        raise DataFileError(f"{z_path}: the decision vector of run {name!r} is missing")
    z = found[1]
    limits = LimitsSpec(boundary_jerk=record.boundary_jerk)
    family = make_family(int(record.M), float(T), scale_power=record.scale_power, zero_jerk=limits.zero_jerk)
    c = coefficients(family, jnp.asarray(z).reshape(3, -1)[:, : family.dim_per_joint], q0[:3], qf[:3])
    return lambda t: with_wrist(evaluate_at(family, c, jnp.asarray(t)), q0, qf, T, jnp.asarray(t), limits.wrist_law)


def model_signals(robot: Robot, m: Motion, payload: float) -> tuple[np.ndarray, np.ndarray]:
    """Motor torque (N·m) and mechanical power (W) of joints 1-3, each (n, 3)."""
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
