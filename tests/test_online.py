"""The online planner: plans from the default pallet's atlas, within the limits and near the
full search; the atlas round-trips through its file; outside the region it falls back and
says so; bad input is one line."""

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.spec import from_config

PICK = [0.0, 1.9, 1.1, 0.0]
ROOT = Path(__file__).resolve().parent.parent
QUICK = {
    "name": "quick",
    "strategy": "none",
    "refine": {"sign_widths": [5.0, 0.25], "abs_widths": [5.0, 0.25], "iterations": 60, "memory": 30},
}


@pytest.fixture(scope="module")
def planner(robot):
    return jp.Planner(robot, M=8, atlas="default", search=QUICK)


def test_a_planned_move_is_within_the_limits_and_near_the_full_search(robot, planner, tmp_path):
    # the online benchmark's first move (experiments/bench/online.py, seed 0) against the best
    # preset's answer on it, as jaxpallet.optimize recorded it in experiments/results/online_reference
    sys.path.insert(0, str(ROOT / "experiments" / "bench"))
    from online import VOLUME, moves

    start, end, payload = moves(1, VOLUME, 0)[0]
    reference = json.loads((ROOT / "experiments" / "results" / "online_reference" / "runs" / "in000.json").read_text())
    r = planner.plan(start, end, payload=payload, duration=3.0)
    assert r.feasible and r.record.search_info.started_from == "atlas" and r.record.limits.grid == 8 * 1000 + 2
    assert r.total <= reference["record"]["energy"]["sum"]["total"] * 1.005
    again = planner.plan(start, end, payload=payload, duration=3.0)
    assert again.total == r.total and planner.last.total_s < 5.0 and planner.last.refine_s > 0  # compiled once
    assert isinstance(r, jp.Result) and r.coefficients.a.shape == (3, 8)
    rows = r.export(tmp_path / "m.csv", dt=0.004).read_text().splitlines()  # the same Result as optimize's: it exports
    assert len([row for row in rows if not row.startswith("#")]) == 1 + 751


def test_the_atlas_round_trips_through_its_file(tmp_path):
    atlas = jp.load_atlas("default")
    path = atlas.save(tmp_path / "atlas.npz")
    back = jp.load_atlas(path)
    np.testing.assert_array_equal(back.z, atlas.z)
    np.testing.assert_array_equal(back.energy, atlas.energy)
    for f in dataclasses.fields(atlas.spec):
        np.testing.assert_array_equal(np.asarray(getattr(back.spec, f.name)), np.asarray(getattr(atlas.spec, f.name)))
    assert back.limits == atlas.limits and back.robot == atlas.robot
    assert back.z.shape == (int(np.prod(atlas.spec.points)), 3 * (2 * 8 - 5)) and back.feasible.all()


def test_a_move_outside_the_region_falls_back_and_says_so(planner):
    r = planner.plan(PICK, [1.2, 1.0, 1.0, 0.0], payload=10.0)
    assert r.feasible and "full search (outside the atlas's region)" in r.record.search_info.started_from
    assert planner.last.fallback_s > 0


def test_an_atlas_build_resumes(robot, tmp_path):
    spec = from_config(
        jp.AtlasSpec,
        {
            "start_low": PICK[:3],
            "start_high": PICK[:3],
            "end_low": [1.8, 0.0, 1.2],
            "end_high": [2.0, 0.0, 1.2],
            "points": [1, 1, 1, 2, 1, 1, 1],
        },
        "atlas",
    )
    lines = []
    atlas = jp.build_atlas(robot, spec, search=QUICK, folder=tmp_path)
    again = jp.build_atlas(robot, spec, search=QUICK, folder=tmp_path, progress=lines.append)
    assert any("2 of 2 nodes read back" in line for line in lines)
    np.testing.assert_array_equal(again.z, atlas.z)
    r = jp.Planner(robot, atlas=atlas, search=QUICK, accept=1.0).plan(PICK, [1.9, 0.0, 1.2, 0.0], payload=0.0)
    assert r.record.search_info.started_from == "atlas" and r.feasible


@pytest.mark.parametrize(
    ("end", "payload", "error", "message"),
    [
        ([3.5, 0.0, 1.0, 0.0], 10.0, jp.UnreachablePoseError, r"^pose \(X, Y, Z, Φ\) = \(3\.5, 0, 1, 0\) is unreachable"),
        ([2.0, 0.0, 1.3, 0.0], 150.0, jp.ConfigError, r"^task\.payload = 150\.0 kg must be in \[0, 120\.0\] \(the rated payload\)$"),
    ],
)
def test_bad_moves_are_one_line(planner, end, payload, error, message):
    with pytest.raises(error, match=message) as err:
        planner.plan(PICK, end, payload=payload)
    assert "\n" not in str(err.value)


def test_a_missing_or_corrupt_atlas_is_one_line(robot, tmp_path):
    with pytest.raises(jp.DataFileError, match=r"nope\.npz: no such atlas file$"):
        jp.Planner(robot, atlas=tmp_path / "nope.npz")
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not an npz at all")
    with pytest.raises(jp.DataFileError, match=r"bad\.npz: not a jaxpallet atlas"):
        jp.load_atlas(bad)
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "jaxpallet",
            "experiment=pallet",
            f"planning.atlas={bad}",
            f"output_dir={tmp_path / 'out'}",
            f"hydra.run.dir={tmp_path}",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [f"error: {bad}: not a jaxpallet atlas (not an .npz file)"]
