"""What the probes share (run from the repository root): the robot, the packaged atlas,
the online benchmark's first-pass rows, its moves and their references."""

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, "experiments/bench")
from online import VOLUME, moves

import jaxpallet as jp
from jaxpallet.io.stores import RunStore
from jaxpallet.search.evolution import SearchSpec
from jaxpallet.search.refine import load_refine

robot = jp.load_robot()
atlas = jp.load_atlas("jaxpallet/atlas_default.npz")
nodes = atlas.spec.nodes()
store = RunStore(Path("experiments/results/online_reference"))
rows = json.load(open("experiments/results/online.json"))["inside, first pass"]["rows"]
ms = moves(200, VOLUME, 0)


def worst(n: int) -> list[int]:
    """The first pass's n moves of the largest gap, the worst first."""
    return sorted(range(200), key=lambda i: -rows[i]["gap_pct"])[:n]


def refinement(name: str, **changes) -> SearchSpec:
    """A search that only refines, by configs/refine/<name>.yaml (with ``changes``)."""
    import dataclasses

    return SearchSpec(name="probe", strategy="none", refine=dataclasses.replace(load_refine(name), **changes))


def move(i: int):
    """Move i: its reference record and vector, its task, its cell's corner weights."""
    rec, zs = store.load(f"in{i:03d}")
    task = jp.task_from_config({"name": "x", "start": ms[i][0], "end": ms[i][1], "duration": 3.0, "payload": ms[i][2]})
    weights = atlas._weights(np.concatenate([ms[i][0][:3], ms[i][1][:3], [ms[i][2]]]))
    return rec, np.asarray(zs), task, weights
