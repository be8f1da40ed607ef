"""The ``export`` job: a run of an ``optimize`` output folder for a robot controller
(``python -m jaxpallet job=export export.results=<folder> export.run=<name>``)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from jaxpallet.io.stores import run_slug
from jaxpallet.jobs.common import say
from jaxpallet.plan.api import load_result
from jaxpallet.plan.export import FORMATS, PERIOD
from jaxpallet.spec import Choice, Flag, Maybe, Text, field, from_config


@dataclasses.dataclass(frozen=True)
class ExportSpec:
    """``export.results`` (an optimize output folder), ``export.run`` (a run's name; None:
    the folder's only run), ``export.dt`` (servo period, s), ``export.format`` (csv or
    ros2), ``export.round_duration`` and ``export.out`` (the file; None: in
    ``<results>/export/``)."""

    SETTING = "export setting"

    results: str = field(rule=Text())
    run: str | None = field(None, rule=Maybe(Text()))
    dt: float = field(0.001, rule=PERIOD, unit="s")
    format: str = field("csv", rule=Choice(FORMATS))
    round_duration: bool = field(False, rule=Flag())
    out: str | None = field(None, rule=Maybe(Text()))


def run(cfg: Any) -> dict[str, Any]:
    """Read the run, write the export, say what was written."""
    spec = from_config(ExportSpec, cfg.get("export"), "export")
    result = load_result(Path(spec.results), spec.run)
    suffix = "csv" if spec.format == "csv" else "yaml"
    out = Path(spec.out) if spec.out else Path(spec.results) / "export" / f"{run_slug(result.name)}_{spec.dt * 1e3:g}ms.{suffix}"
    path = result.export(out, dt=spec.dt, format=spec.format, round_duration=spec.round_duration)
    say(f"exported {result.name!r} ({result.law}{f', M = {result.M}' if result.M else ''}) at {spec.dt:g} s to {path}")
    return {"path": str(path), "run": result.name}
