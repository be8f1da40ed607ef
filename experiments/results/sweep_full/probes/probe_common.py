"""What the sweep probes share: the sweep of experiment=sweep_m under limits ``lim`` (its
specs and a SweepRun) and the last record of each order of a sweep.jsonl, with its
decision vector's decoder."""

import base64
import json

import numpy as np

import jaxpallet as jp
from jaxpallet.cli import compose_config
from jaxpallet.jobs.sweep import _specs
from jaxpallet.studies import sweep as sw


def decode(s: str) -> np.ndarray:
    """A record's decision vector (base64 of little-endian float64, 3 joints)."""
    return np.frombuffer(base64.b64decode(s), dtype="<f8").reshape(3, -1).copy()


def sweep_setup(lim: str, records: str):
    """(run, search, spec, seed, limits, task, last): the sweep's set-up and the last
    record of each order in ``records``."""
    robot, task = jp.load_robot(), jp.load_task("paper")
    _, search, spec, seed, limits, energy = _specs(compose_config(["experiment=sweep_m", f"limits={lim}"]))
    run = sw.SweepRun(robot, task, search, spec, seed, limits=limits, energy=energy)
    last = {}
    for line in open(records):
        r = json.loads(line)
        last[r["M"]] = r
    return run, search, spec, seed, limits, task, last
