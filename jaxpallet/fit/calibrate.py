"""Calibrate the parameters the paper leaves out against its own 3-4-5 figures (docs/reference/model.md §6).

Unknowns: the turret's I_zz, the balancing weight m_cw, the spring preload F0 and the
winding resistance R. Targets: the paper's mechanical (Table 11), total and dissipation
(Table 16) energies per joint on the 3-4-5 task. The fit is a bounded, weighted
least-squares problem solved by Levenberg-Marquardt (:mod:`jaxpallet.lsq`), with the
Jacobian from ``jax.jacfwd`` through the whole model (float64):

    minimise ½ Σ_k (w_k (E_k(p) − E_k*) / E_k*)² + ½ Σ_j ((p_j − μ_j) / s_j)²

over p inside its bounds (a logistic map keeps every iterate strictly inside them). The
second sum is an optional Gaussian prior: the paper's figures barely depend on I_zz
(the waist torque keeps one sign on the 3-4-5 task, so its mechanical energy is friction
work plus coupling, whatever I_zz is), so I_zz is held near a physical estimate.

The waist cannot match: its friction alone (896 J on the task, eq 26-27 as printed)
exceeds the paper's 799 J of waist dissipation and depends on no fitted parameter. Its
targets are given weight 0 by default and their residuals are printed beside the rest.

Run ``python -m jaxpallet experiment=calibrate`` (``calibrate.write=false`` to only
print); the job (:mod:`jaxpallet.jobs.calibrate`) writes the fitted values with provenance
to the robot's calibration file, where :func:`jaxpallet.load_robot` reads them.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
from collections.abc import Mapping, Sequence
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import yaml

from jaxpallet.errors import ConfigError
from jaxpallet.fit.lsq import Bound, levenberg_marquardt
from jaxpallet.model.baseline import polynomial_baseline
from jaxpallet.model.energy import Energy, energy
from jaxpallet.model.robot import JOINT_NAMES, Robot
from jaxpallet.model.task import Task

QUANTITIES = ("mechanical", "total", "dissipation")


@dataclasses.dataclass(frozen=True)
class Target:
    """One of the paper's figures: the energy of a joint, J, with its weight."""

    joint: str
    quantity: str
    value: float
    weight: float
    source: str = ""


@dataclasses.dataclass(frozen=True)
class Unknown:
    """A parameter to fit, by config name, with its start value, bounds and prior."""

    name: str
    initial: float
    lower: float
    upper: float
    unit: str = ""
    prior_mean: float | None = None
    prior_std: float | None = None


@dataclasses.dataclass
class CalibrationResult:
    values: dict[str, float]
    energy: Energy
    targets: list[Target]
    unknowns: list[Unknown]
    cost: float
    iterations: int
    converged: bool

    def rows(self) -> list[dict[str, Any]]:
        """Paper vs model for every target: joint, quantity, paper, model, error %, weight."""
        out = []
        for t in self.targets:
            model = float(getattr(self.energy, t.quantity)[JOINT_NAMES.index(t.joint)])
            out.append(
                {
                    "joint": t.joint,
                    "quantity": t.quantity,
                    "paper": t.value,
                    "model": model,
                    "error_pct": 100.0 * (model - t.value) / t.value,
                    "weight": t.weight,
                }
            )
        return out


def calibrate(
    robot: Robot,
    task: Task,
    targets: Sequence[Target],
    unknowns: Sequence[Unknown],
    samples: int = 1000,
    max_iterations: int = 100,
    tolerance: float = 1e-12,
) -> CalibrationResult:
    """Fit ``unknowns`` so the 3-4-5 energies of ``task`` match ``targets``.

    Levenberg-Marquardt on logistic-mapped parameters (bounds hold strictly), Jacobian by
    ``jax.jacfwd``; stops when the cost changes by less than ``tolerance`` relative.
    """
    names = [u.name for u in unknowns]
    for u in unknowns:
        if not u.lower < u.upper or not u.lower <= u.initial <= u.upper:
            raise ConfigError(f"calibrate.unknowns.{u.name}: need lower < upper and initial inside, got {u}")
    for t in targets:
        if t.quantity not in QUANTITIES or t.joint not in JOINT_NAMES:
            raise ConfigError(f"calibrate target {t.joint}.{t.quantity}: joint must be one of {JOINT_NAMES}, quantity one of {QUANTITIES}")
    base = polynomial_baseline(robot, task, samples)
    grid, motion = base.grid, base.motion
    jidx = jnp.array([JOINT_NAMES.index(t.joint) for t in targets])
    values = jnp.array([t.value for t in targets])
    weights = jnp.array([t.weight for t in targets])
    prior = [(i, u.prior_mean, u.prior_std) for i, u in enumerate(unknowns) if u.prior_std]

    def model(p):
        r = robot.with_params(dict(zip(names, p, strict=True)))
        return energy(r, grid, motion.q[:, :3], motion.qd[:, :3], motion.qdd[:, :3], payload=task.payload)

    def residuals(p):
        e = model(p)
        figures = jnp.stack([getattr(e, t.quantity) for t in targets])[jnp.arange(len(targets)), jidx]
        r = weights * (figures - values) / values
        if prior:
            r = jnp.concatenate([r, jnp.stack([(p[i] - m) / s for i, m, s in prior])])
        return r

    fit = levenberg_marquardt(
        residuals,
        [u.initial for u in unknowns],
        [Bound(u.lower, u.upper) for u in unknowns],
        max_iterations=max_iterations,
        tolerance=tolerance,
    )
    return CalibrationResult(
        values={n: float(x) for n, x in zip(names, fit.p, strict=True)},
        energy=jax.tree_util.tree_map(np.asarray, model(jnp.asarray(fit.p))),
        targets=list(targets),
        unknowns=list(unknowns),
        cost=fit.cost,
        iterations=fit.iterations,
        converged=fit.converged,
    )


def calibration_document(result: CalibrationResult, robot_name: str, task: Task, samples: int) -> str:
    """The calibration file's text: the fitted values with their provenance, as the robot
    config reads them (``fitted: {name: {value, unit, source, bounds, prior}}``)."""
    doc = {
        "robot": robot_name,
        "written": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "method": (
            "weighted least squares on relative energy errors, Levenberg-Marquardt with jax.jacfwd, logistic bounds (jaxpallet.calibrate)"
        ),
        "data": (
            f"3-4-5 law of task '{task.name}' (T = {float(task.duration):g} s), {samples} midpoint samples; "
            "targets: Table 11 mechanical, Table 16 total and dissipation"
        ),
        "cost": result.cost,
        "iterations": result.iterations,
        "fitted": {
            u.name: {
                "value": result.values[u.name],
                "unit": u.unit,
                "source": "calibrated",
                "bounds": [u.lower, u.upper],
                **({"prior": [u.prior_mean, u.prior_std]} if u.prior_std else {}),
            }
            for u in result.unknowns
        },
        "residuals": [{k: (round(v, 6) if isinstance(v, float) else v) for k, v in row.items()} for row in result.rows()],
    }
    header = "# Written by `python -m jaxpallet experiment=calibrate`; rerun it rather than editing by hand.\n"
    return header + yaml.safe_dump(doc, sort_keys=False, allow_unicode=True)


def targets_from_config(cfg: Mapping) -> list[Target]:
    out = []
    for joint, quantities in cfg.items():
        for quantity, spec in quantities.items():
            spec = spec if isinstance(spec, Mapping) else {"value": spec}
            out.append(Target(joint, quantity, float(spec["value"]), float(spec.get("weight", 1.0)), str(spec.get("source", ""))))
    return out


def unknowns_from_config(cfg: Mapping, robot_cfg: Mapping) -> list[Unknown]:
    out = []
    for name, spec in cfg.items():
        section, _, key = name.rpartition(".")
        entry = robot_cfg.get(section, {}).get(key)
        if not isinstance(entry, Mapping):
            raise ConfigError(f"calibrate.unknowns: the robot has no parameter {name!r}")
        lower, upper = spec.get("bounds", entry.get("bounds", [None, None]))
        if lower is None or upper is None:
            raise ConfigError(f"calibrate.unknowns.{name}: no bounds in the robot config or the calibrate config")
        out.append(
            Unknown(
                name=name,
                initial=float(spec["initial"]),
                lower=float(lower),
                upper=float(upper),
                unit=str(entry.get("unit", "")),
                prior_mean=None if spec.get("prior_mean") is None else float(spec["prior_mean"]),
                prior_std=None if spec.get("prior_std") is None else float(spec["prior_std"]),
            )
        )
    return out
