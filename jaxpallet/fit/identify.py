"""Friction identification from steady-state runs (§2.2.2, eq 24-25, 28, 30-34).

At a constant speed there is no inertial torque, so the motor torque is friction plus
whatever the pose costs (gravity and the spring). Two ways to measure friction:

- **direct** (the waist, whose axis is vertical, eq 28): the motor torque *is* the friction;
  CSV columns ``speed_deg_s, motor_torque_Nm``.
- **reciprocating** (shoulder and elbow, eq 30-34): runs at +v and at −v through the same
  pose give u1 = τ_g + F(v) and u2 = τ_g − F(v) (the RV reducers are symmetric, eq 32), so
  friction F(v) = (u1 − u2)/2 (eq 33) and the pose torque τ_g = (u1 + u2)/2 (eq 34);
  CSV columns ``speed_deg_s, torque_forward_Nm, torque_reverse_Nm``.

Speeds are joint speeds in °/s (as the paper's sampling plan), torques motor-side N·m.
The fit is least squares (eq 24-25) of the Stribeck parameters (Mfc, Mfs, ωs, σ) through
the model's own multi-stage reducer friction (:func:`jaxpallet.friction.reducer_friction`,
the printed waist signs included), so a fit of the model's own curve returns Tables 2-4.
Standard errors come from the Gauss-Newton covariance.

The job ``experiment=identify`` (:mod:`jaxpallet.jobs.identify`) writes ``identify.json``,
``friction_fit.png`` (like the paper's Figures 5-7) and ``identified_friction.yaml``, a
robot-config override file: ``python -m jaxpallet robot.overrides=<that file>``, or in
Python ``jaxpallet.load_robot(overrides_file=path)``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import jax.numpy as jnp
import numpy as np

from jaxpallet.errors import ConfigError, DataFileError
from jaxpallet.fit.lsq import Bound, levenberg_marquardt
from jaxpallet.io.measured import read_columns
from jaxpallet.model.friction import reducer_friction
from jaxpallet.model.robot import JOINT_NAMES, Robot

PARAMETERS = ("coulomb", "static", "stribeck_velocity", "viscous")
"""Mfc (N·m), Mfs (N·m), ωs (motor-shaft rad/s), σ (N·m·s/rad): the robot config's names."""
LABELS = ("Mfc", "Mfs", "ωs", "σ")
UNITS = ("N m", "N m", "rad/s", "N m s/rad")
DIRECT = ("speed_deg_s", "motor_torque_Nm")
RECIPROCATING = ("speed_deg_s", "torque_forward_Nm", "torque_reverse_Nm")
MIN_ROWS = 6  # four parameters, and some left to judge the fit


@dataclasses.dataclass
class Measurement:
    """Steady-state friction data of one joint: speed (rad/s), friction (motor N·m) and,
    for reciprocating runs, the pose torque (gravity + spring, motor N·m) per row."""

    speed: np.ndarray
    friction: np.ndarray
    pose_torque: np.ndarray | None
    method: str
    path: Path


def separate_reciprocating(u_forward: np.ndarray, u_reverse: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(friction, pose torque) = ((u1 − u2)/2, (u1 + u2)/2), eq 33-34."""
    u1, u2 = np.asarray(u_forward), np.asarray(u_reverse)
    return 0.5 * (u1 - u2), 0.5 * (u1 + u2)


def read_measurement(path: str | Path) -> Measurement:
    """Read a direct or reciprocating friction CSV (the method follows from its columns)."""
    path = Path(path)
    cols = read_columns(path, ("speed_deg_s",), optional=(*DIRECT[1:], *RECIPROCATING[1:]), min_rows=MIN_ROWS, nonnegative=("speed_deg_s",))
    if all(c in cols for c in RECIPROCATING[1:]):
        friction, pose = separate_reciprocating(cols["torque_forward_Nm"], cols["torque_reverse_Nm"])
        method = "reciprocating"
    elif "motor_torque_Nm" in cols:
        friction, pose, method = cols["motor_torque_Nm"], None, "direct"
    else:
        raise DataFileError(
            f"{path}: missing column 'motor_torque_Nm' (direct method) or 'torque_forward_Nm' and "
            "'torque_reverse_Nm' (reciprocating method)"
        )
    speed = np.deg2rad(cols["speed_deg_s"])
    return Measurement(speed=speed, friction=friction, pose_torque=pose, method=method, path=path)


def friction_curve(robot: Robot, joint: int, params: Any, speed: Any) -> Any:
    """Motor-side friction of joint ``joint`` at joint speeds ``speed`` (rad/s) with
    Stribeck parameters ``params`` = (Mfc, Mfs, ωs, σ): the model's own reducer law."""
    d = robot.drive
    return reducer_friction(d.stages[joint], d.stage_signs[joint], tuple(params), jnp.asarray(speed))


def initial_guess(robot: Robot, joint: int, m: Measurement) -> np.ndarray:
    """A start for the fit from the data alone: σ from the slope at the fastest points,
    Mfc the intercept, Mfs the largest low-speed level, ωs a tenth of the top motor speed."""
    order = np.argsort(m.speed)
    v, f = m.speed[order], m.friction[order]
    motor = float(friction_speed_ratio(robot, joint))
    hi = v > 0.5 * v.max()
    slope, intercept = np.polyfit(v[hi] * motor, f[hi], 1) if hi.sum() >= 2 else (0.0, float(f[-1]))
    moving = v > 0
    static = float(np.max(f[moving][: max(3, moving.sum() // 3)])) if moving.any() else float(np.max(f))
    return np.array([max(intercept, 1e-3), max(static, 1e-3), max(0.1 * v.max() * motor, 1e-2), max(slope, 1e-5)])


def friction_speed_ratio(robot: Robot, joint: int) -> float:
    """Motor speed per unit joint speed (the product of the stage ratios)."""
    return float(np.prod(np.asarray(robot.drive.stages[joint])))


@dataclasses.dataclass
class Identification:
    joint: str
    method: str
    params: np.ndarray
    std_errors: np.ndarray
    rms_residual: float
    residuals: np.ndarray
    iterations: int
    converged: bool
    pose_torque_mean: float | None

    def as_dict(self, reference: np.ndarray | None = None) -> dict[str, Any]:
        out: dict[str, Any] = {
            "joint": self.joint,
            "method": self.method,
            "parameters": {
                name: {"value": float(v), "std_error": float(s), "unit": u}
                for name, v, s, u in zip(PARAMETERS, self.params, self.std_errors, UNITS, strict=True)
            },
            "rms_residual_Nm": self.rms_residual,
            "iterations": self.iterations,
            "converged": self.converged,
            "pose_torque_mean_Nm": self.pose_torque_mean,
        }
        if reference is not None:
            for name, ref in zip(PARAMETERS, reference, strict=True):
                p = out["parameters"][name]
                p["table_value"] = float(ref)
                p["relative_difference"] = float(p["value"] / ref - 1.0)
                p["within_3_std_errors"] = bool(abs(p["value"] - ref) <= 3.0 * p["std_error"])
        return out


def identify(robot: Robot, joint: str, m: Measurement, initial: np.ndarray | None = None) -> Identification:
    """Least-squares Stribeck parameters of ``joint`` from a measurement (eq 24-25)."""
    if joint not in JOINT_NAMES:
        raise ConfigError(f"identify.joint = {joint!r} must be one of {', '.join(JOINT_NAMES)}")
    j = JOINT_NAMES.index(joint)
    speed, observed = jnp.asarray(m.speed), jnp.asarray(m.friction)
    start = initial_guess(robot, j, m) if initial is None else np.asarray(initial)
    fit = levenberg_marquardt(
        lambda p: friction_curve(robot, j, p, speed) - observed,  # e = τ̂ − τ (eq 24)
        start,
        [Bound(0.0)] * 4,
        max_iterations=500,
        tolerance=1e-15,
    )
    return Identification(
        joint=joint,
        method=m.method,
        params=fit.p,
        std_errors=fit.standard_errors(),
        rms_residual=float(np.sqrt(np.mean(fit.residuals**2))),
        residuals=fit.residuals,
        iterations=fit.iterations,
        converged=fit.converged,
        pose_torque_mean=None if m.pose_torque is None else float(np.mean(m.pose_torque)),
    )


def override_document(robot: Robot, result: Identification, source: str) -> dict[str, Any]:
    """Robot-config overrides that replace one joint's Stribeck parameters."""
    j = JOINT_NAMES.index(result.joint)
    doc = {}
    for name, value in zip(PARAMETERS, result.params, strict=True):
        arr = np.asarray(getattr(robot.friction, name), dtype=float).copy()
        arr[j] = float(value)
        doc[f"friction.{name}"] = arr.tolist()
    return {"source": source, "overrides": doc}
