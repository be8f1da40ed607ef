"""Calibrate the parameters the paper leaves out against its own 3-4-5 figures (MODEL.md §6).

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

Run ``python -m jaxpallet.calibrate`` (Hydra overrides welcome, e.g.
``calibrate.write=false``); it writes the fitted values with provenance to the robot's
calibration file, where :func:`jaxpallet.load_robot` reads them.
"""

from __future__ import annotations

import copy
import dataclasses
import datetime as _dt
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import yaml

from jaxpallet._io import atomic_write_text
from jaxpallet.configs import CONFIG_DIR, as_plain
from jaxpallet.energy_model import Energy, TimeGrid, energy
from jaxpallet.errors import ConfigError
from jaxpallet.lsq import Bound, levenberg_marquardt
from jaxpallet.robot import JOINT_NAMES, Robot, robot_from_config
from jaxpallet.task import Task, joint_boundary, task_from_config
from jaxpallet.trajectory import poly345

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


def motion_345(robot: Robot, task: Task, samples: int) -> tuple[TimeGrid, Any]:
    """The 3-4-5 law of a task on a midpoint grid of ``samples`` cells."""
    q0, qf = joint_boundary(robot, task)
    grid = TimeGrid.midpoint(task.duration, samples)
    return grid, poly345(q0, qf, task.duration, grid.t)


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
    grid, motion = motion_345(robot, task, samples)
    jidx = jnp.array([JOINT_NAMES.index(t.joint) for t in targets])
    values = jnp.array([t.value for t in targets])
    weights = jnp.array([t.weight for t in targets])
    prior = [(i, u.prior_mean, u.prior_std) for i, u in enumerate(unknowns) if u.prior_std]

    def model(p):
        r = robot.with_params(dict(zip(names, p, strict=True)))
        return energy(r, grid, motion.q[:, :3], motion.qd[:, :3], motion.qdd[:, :3])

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


# ----------------------------------------------------------------------------- reporting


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
    lines = ["| parameter | value | unit | bounds | prior |", "|---|---:|---|---|---|"]
    for u in result.unknowns:
        prior = f"{u.prior_mean:g} ± {u.prior_std:g}" if u.prior_std else "none"
        lines.append(f"| {u.name} | {result.values[u.name]:.6g} | {u.unit} | [{u.lower:g}, {u.upper:g}] | {prior} |")
    return "\n".join(lines)


def write_calibration(path: Path, result: CalibrationResult, robot_name: str, task: Task, samples: int) -> None:
    """Write the fitted values and their provenance where the robot config reads them."""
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
    header = "# Written by `python -m jaxpallet.calibrate`; rerun it rather than editing by hand.\n"
    atomic_write_text(path, header + yaml.safe_dump(doc, sort_keys=False, allow_unicode=True))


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


def run(cfg: Any) -> dict[str, Any]:
    """The ``calibrate`` job: fit, print the tables, write the calibration file."""
    cfg = as_plain(cfg)
    robot_cfg, ccfg = cfg["robot"], cfg["calibrate"]
    unknowns = unknowns_from_config(ccfg["unknowns"], robot_cfg)
    start = {u.name: u.initial for u in unknowns}
    # The fit starts from the configured initial values, not from an earlier calibration.
    seeded = copy.deepcopy(robot_cfg)
    for name, value in start.items():
        section, _, key = name.rpartition(".")
        seeded[section][key] = {**seeded[section][key], "value": value}
    robot = robot_from_config(seeded)
    task = task_from_config(cfg["task"])
    samples = int(ccfg.get("samples", 1000))
    result = calibrate(robot, task, targets_from_config(ccfg["targets"]), unknowns, samples=samples)
    print(f"Calibration of {robot.name} on the 3-4-5 law of task '{task.name}' ({result.iterations} LM iterations, cost {result.cost:.3e})")
    print(format_values(result))
    print()
    print(format_table(result))
    total = result.energy.total
    joints = ", ".join(f"{j} {v:.2f}" for j, v in zip(JOINT_NAMES, total, strict=True))
    print(f"\n3-4-5 total energy: {float(np.sum(total)):.2f} J ({joints})")
    if ccfg.get("write", True):
        path = Path(robot_cfg["calibration"])
        path = path if path.is_absolute() else CONFIG_DIR / "robot" / path
        write_calibration(path, result, robot.name, task, samples)
        print(f"wrote {path}")
    return {"values": result.values, "rows": result.rows(), "cost": result.cost, "converged": result.converged}


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m jaxpallet.calibrate [hydra overrides]``."""
    from jaxpallet.app import compose_config, exit_on_error

    argv = list(sys.argv[1:] if argv is None else argv)
    return exit_on_error(lambda: run(compose_config(["experiment=calibrate", *argv])))


if __name__ == "__main__":
    raise SystemExit(main())
