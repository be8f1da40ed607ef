"""The ``identify`` job: one joint's Stribeck friction from a steady-state CSV."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from jaxpallet.fit.identify import LABELS, PARAMETERS, UNITS, identify, override_document, read_measurement
from jaxpallet.io.files import atomic_write
from jaxpallet.jobs.common import output_directory, say
from jaxpallet.model.load import robot_from_config
from jaxpallet.model.robot import JOINT_NAMES
from jaxpallet.report.fit import plot_fit
from jaxpallet.spec import Choice, Text, field, from_config


@dataclasses.dataclass(frozen=True)
class IdentifySpec:
    """``identify.joint`` (waist, shoulder or elbow) and ``identify.data`` (a CSV path)."""

    SETTING = "identify setting"

    joint: str = field(rule=Choice(JOINT_NAMES))
    data: str = field(rule=Text())


def run(cfg: Any) -> dict[str, Any]:
    """Fit, write identify.json, identified_friction.yaml and friction_fit.png, print the table."""
    robot = robot_from_config(cfg.robot)
    spec = from_config(IdentifySpec, cfg.identify, "identify")
    joint, data = spec.joint, Path(spec.data)
    m = read_measurement(data)
    result = identify(robot, joint, m)
    j = JOINT_NAMES.index(joint)
    reference = np.array([float(getattr(robot.friction, name)[j]) for name in PARAMETERS])
    out = output_directory(cfg)
    doc = result.as_dict(reference)
    doc["data"] = str(data)
    atomic_write(out / "identify.json", json.dumps(doc, indent=1))
    override = override_document(robot, result, f"identified by `jaxpallet experiment=identify` from {data} ({m.method} method)")
    atomic_write(out / "identified_friction.yaml", yaml.safe_dump(override, sort_keys=False, allow_unicode=True))
    plot_fit(out / "friction_fit.png", robot, result, m, reference)
    say(f"{joint} friction from {data} ({m.method}, {len(m.speed)} speeds), {result.iterations} LM iterations")
    say("| parameter | identified | std error | robot config | difference |")
    say("|---|---:|---:|---:|---:|")
    for label, name, unit in zip(LABELS, PARAMETERS, UNITS, strict=True):
        p = doc["parameters"][name]
        diff = 100 * p["relative_difference"]
        say(f"| {label} ({unit}) | {p['value']:.6g} | {p['std_error']:.2g} | {p['table_value']:.6g} | {diff:+.3f}% |")
    line = f"RMS residual {result.rms_residual:.3g} N·m"
    if result.pose_torque_mean is not None:
        line += f"; pose torque (gravity + spring, eq 34) {result.pose_torque_mean:.4g} N·m motor side"
    say(line)
    say(f"wrote {out / 'identified_friction.yaml'} (load with robot.overrides=<that file>)")
    return doc
