"""The ``validate`` job: the model against a measured run (Table 11, Figures 12 and 15)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

from jaxpallet.errors import DataFileError
from jaxpallet.fit.validate import POWER, TORQUE, trajectory_function, validate
from jaxpallet.io.files import atomic_write
from jaxpallet.io.measured import read_columns
from jaxpallet.jobs.common import load_setup, output_directory, say
from jaxpallet.report.fit import plot_validation, table11
from jaxpallet.spec import Text, Whole, field, from_config


@dataclasses.dataclass(frozen=True)
class ValidateSpec:
    """``validate.data`` (a CSV path), ``validate.trajectory`` (poly345, or
    ``{results: <optimize output folder>, run: <run name>}``) and ``validate.order`` (the
    polynomial order of the smoothing fit, 1 to 30)."""

    SETTING = "validate setting"

    data: str = field(rule=Text())
    trajectory: Any = field("poly345")
    order: int = field(10, rule=Whole(min=1, max=30))


def run(cfg: Any) -> dict[str, Any]:
    """Simulate the run, compare with the measurement, write validation.json, table11.md, figures."""
    setup = load_setup(cfg)
    spec = from_config(ValidateSpec, cfg.validate, "validate")
    path = Path(spec.data)
    data = read_columns(path, ("time_s", *TORQUE, *POWER), min_rows=spec.order + 2, increasing="time_s")
    motion = trajectory_function(setup.robot, setup.task, spec.trajectory)
    try:
        result = validate(setup.robot, setup.task, motion, data, spec.order)
    except DataFileError as exc:
        raise DataFileError(f"{path}: {exc}") from None
    out = output_directory(cfg)
    doc = {k: v for k, v in result.items() if k != "series"} | {"data": str(path)}
    atomic_write(out / "validation.json", json.dumps(doc, indent=1))
    atomic_write(out / "table11.md", table11(result) + "\n")
    plot_validation(out, result)
    say(f"validation of the model against {path} (polynomial order {spec.order})")
    say(table11(result))
    for r in result["joints"]:
        say(f"  {r['joint']}: torque RMS error {r['torque_rms_error_Nm']:.3g} N·m (peak {r['torque_peak_Nm']:.3g} N·m)")
    say(f"wrote {out / 'validation.json'}, {out / 'table11.md'} and the figures")
    return doc
