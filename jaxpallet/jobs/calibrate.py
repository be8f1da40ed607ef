"""The ``calibrate`` job: fit the parameters the paper leaves out, print the tables, write
the calibration file (``python -m jaxpallet experiment=calibrate``)."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np

from jaxpallet.fit.calibrate import calibrate, calibration_document, targets_from_config, unknowns_from_config
from jaxpallet.io.configs import CONFIG_DIR
from jaxpallet.io.files import atomic_write
from jaxpallet.jobs.common import say
from jaxpallet.model.load import robot_from_config
from jaxpallet.model.robot import JOINT_NAMES
from jaxpallet.model.task import task_from_config
from jaxpallet.report.fit import format_table, format_values
from jaxpallet.spec import plain


def run(cfg: Any) -> dict[str, Any]:
    """Fit, print the tables, write the calibration file (unless ``calibrate.write=false``)."""
    cfg = plain(cfg)
    robot_cfg, ccfg = cfg["robot"], cfg["calibrate"]
    unknowns = unknowns_from_config(ccfg["unknowns"], robot_cfg)
    # The fit starts from the configured initial values, not from an earlier calibration.
    seeded = copy.deepcopy(robot_cfg)
    for u in unknowns:
        section, _, key = u.name.rpartition(".")
        seeded[section][key] = {**seeded[section][key], "value": u.initial}
    robot = robot_from_config(seeded)
    task = task_from_config(cfg["task"])
    samples = int(ccfg.get("samples", 1000))
    result = calibrate(robot, task, targets_from_config(ccfg["targets"]), unknowns, samples=samples)
    say(f"Calibration of {robot.name} on the 3-4-5 law of task '{task.name}' ({result.iterations} LM iterations, cost {result.cost:.3e})")
    say(format_values(result))
    say("")
    say(format_table(result))
    total = result.energy.total
    joints = ", ".join(f"{j} {v:.2f}" for j, v in zip(JOINT_NAMES, total, strict=True))
    say(f"\n3-4-5 total energy: {float(np.sum(total)):.2f} J ({joints})")
    if ccfg.get("write", True):
        path = Path(robot_cfg["calibration"])
        path = path if path.is_absolute() else CONFIG_DIR / "robot" / path
        atomic_write(path, calibration_document(result, robot.name, task, samples))
        say(f"wrote {path}")
    return {"values": result.values, "rows": result.rows(), "cost": result.cost, "converged": result.converged}
