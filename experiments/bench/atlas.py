"""Build an atlas of solved moves (the online planner's and the pallet's), resumably, and
report what it cost and what it holds.

    .venv/bin/python experiments/bench/atlas.py                       # configs/atlas/default.yaml
    .venv/bin/python experiments/bench/atlas.py --atlas return        # configs/atlas/return.yaml
    .venv/bin/python experiments/bench/atlas.py --install             # ... then copy it into the package

Runs :func:`jaxpallet.build_atlas` (every node by the best preset and by a refinement from
each basin of the nearest node solved before, the distinct answers kept) into
``--folder`` (one file a node: an interrupted build resumes there, and several processes
may build into one folder), writes the atlas next to it, and prints one table: nodes,
basins a node (how many nodes keep 1, 2, 3 ... distinct answers), the energies, how many
answers lie within the limits, the build's seconds (every node's, summed over the processes
that solved them; median and slowest node) and the file's size. ``--install`` copies the
file to ``jaxpallet/atlas_<name>.npz`` (the packaged atlas the planner and the pallet load).

A region with ``searched`` (a lattice of its nodes by the full search, the rest filled from
it) can start from a finished build of that lattice alone (``--lattice-from FOLDER``, the
same search, limits and basins; its nodes' key is checked; or the atlas file such a build
wrote): its nodes are copied under their indices in the finer grid, and are what this build
would compute (the lattice is solved first, in the same order, each node from the same
neighbours).
"""

from __future__ import annotations

import argparse
import dataclasses
import shutil
import time
from pathlib import Path

import numpy as np
from common import machine

import jaxpallet as jp
from jaxpallet.cell.atlas import atlas_document, node_store, robot_key
from jaxpallet.io.configs import load_preset
from jaxpallet.model.limits import DEFAULT
from jaxpallet.spec import from_config

PACKAGE = Path(__file__).resolve().parents[2] / "jaxpallet"


def node_seconds(folder: Path) -> np.ndarray:
    """The seconds each node of a build folder took (as its node file records)."""
    return np.asarray([node_seconds_of(path) for path in sorted((folder / "nodes").glob("node_*.npz"))])


def seed_lattice(robot, spec: jp.AtlasSpec, folder: Path, source: Path) -> int:
    """Copy a finished build of ``spec``'s lattice (its build folder, or the atlas file it
    wrote) into this build's folder, each node under its index in ``spec``'s grid; returns
    the nodes copied."""
    coarse, index = spec.lattice()
    mine = node_store(robot, spec, folder)
    if source.suffix == ".npz":  # an atlas file: of this lattice, robot and limits
        atlas = jp.load_atlas(source)
        same = atlas_document(atlas.spec) == atlas_document(coarse) and atlas.limits == dataclasses.asdict(DEFAULT)
        if not same or atlas.robot != robot_key(robot):
            raise SystemExit(f"{source}: not an atlas of this region's lattice for this robot under the default limits")
        nodes = {j: (atlas.z[j], atlas.energy[j], atlas.feasible[j]) for j in range(len(index))}
        seconds = np.full(len(index), atlas.built_s / len(index))
    else:
        theirs = node_store(robot, coarse, source)
        nodes, _ = theirs.load()  # (refuses a folder of another build)
        seconds = np.array([node_seconds_of(theirs.path(j)) for j in range(len(nodes))])
    if len(nodes) != len(index):
        raise SystemExit(f"{source}: {len(nodes)} of the lattice's {len(index)} nodes solved: finish that build first")
    for j, i in enumerate(index):
        mine.save(int(i), *nodes[j], seconds=float(seconds[j]))
    return len(index)


def node_seconds_of(path: Path) -> float:
    with np.load(path, allow_pickle=False) as d:
        return float(d["seconds"]) if "seconds" in d.files else np.nan


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--atlas", default="default", help="a config of configs/atlas/ (default, return)")
    ap.add_argument("--folder", default=None, help="the build folder (default outputs/atlas_bench/<atlas>; a rerun resumes)")
    ap.add_argument("--install", action="store_true", help="copy the atlas into the package (jaxpallet/atlas_<atlas>.npz)")
    ap.add_argument("--lattice-from", default=None, help="a finished build of the region's searched lattice alone: its nodes are reused")
    args = ap.parse_args()
    folder = Path(args.folder or f"outputs/atlas_bench/{args.atlas}")
    robot = jp.load_robot()
    region = load_preset("atlas", args.atlas)
    if args.lattice_from:
        n = seed_lattice(robot, from_config(jp.AtlasSpec, region, "atlas"), folder, Path(args.lattice_from))
        print(f"{n} lattice nodes copied from {args.lattice_from}", flush=True)
    t0 = time.perf_counter()
    atlas = jp.build_atlas(robot, region, folder=folder, progress=lambda line: print(line, flush=True))
    wall = time.perf_counter() - t0
    path = atlas.save(folder / "atlas.npz")
    kept = np.sum(np.isfinite(atlas.energy), axis=1)
    seconds = node_seconds(folder)
    energies = atlas.energy[np.isfinite(atlas.energy)]
    print(f"\nmachine: {machine()}; configs/atlas/{args.atlas}.yaml, built into {folder}\n")
    print("| nodes | basins a node (nodes keeping 1, 2, ...) | energies J | answers within the limits | build s (all nodes) "
          "| this run s | node s median / max | file |")  # fmt: skip
    print("|---:|---|---|---:|---:|---:|---|---:|")
    histogram = ", ".join(f"{b}: {int(np.sum(kept == b))}" for b in range(1, atlas.basins + 1))
    within = f"{int(np.sum(atlas.feasible))} of {int(kept.sum())}"
    node_s = f"{np.nanmedian(seconds):.1f} / {np.nanmax(seconds):.1f}"
    print(
        f"| {len(kept)} | {histogram} | {energies.min():.1f} to {energies.max():.1f} | {within} "
        f"| {atlas.built_s:.0f} | {wall:.0f} | {node_s} | {path.stat().st_size / 1024:.1f} KiB |"
    )
    if args.install:
        target = PACKAGE / f"atlas_{args.atlas}.npz"
        shutil.copyfile(path, target)
        print(f"\ninstalled as {target}")


if __name__ == "__main__":
    main()
