"""The ``atlas`` job: solve the moves of a region's grid for the online planner
(``python -m jaxpallet experiment=atlas``); writes ``atlas.npz`` (and ``nodes/``, so that an
interrupted build resumes)."""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

from jaxpallet.cell.atlas import Atlas, AtlasSpec, build_atlas
from jaxpallet.jobs.common import output_directory, say
from jaxpallet.model.limits import limits_from_config
from jaxpallet.model.load import robot_from_config
from jaxpallet.spec import from_config, plain


def run(cfg: Any) -> Atlas:
    """Build the atlas of ``cfg.atlas`` with ``cfg.search`` under ``cfg.limits``; save it."""
    robot = robot_from_config(cfg.robot)
    spec = from_config(AtlasSpec, cfg.get("atlas"), "atlas")
    out = output_directory(cfg)
    nodes = int(np.prod(spec.shape))
    payloads = f"{spec.payload_low:g}-{spec.payload_high:g} kg"
    say(f"jaxpallet atlas: {nodes} moves of T = {spec.duration:g} s, M = {spec.M}, payloads {payloads}; output in {out}")
    atlas = build_atlas(robot, spec, limits=limits_from_config(cfg.get("limits")), search=plain(cfg.search), folder=out, progress=say)
    path = atlas.save(out / "atlas.npz")
    finite = atlas.energy[np.isfinite(atlas.energy)]
    energies = f"{finite.min():.1f} to {finite.max():.1f} J"
    within = f"{int(np.sum(atlas.feasible))} of their {finite.size} answers within the limits"
    say(f"{nodes} nodes, {within}, energies {energies}, {atlas.built_s:.0f} s")
    print(f"wrote {path}", file=sys.stderr, flush=True)
    return atlas
