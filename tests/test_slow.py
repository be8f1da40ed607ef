"""Long checks of the targets, run with `make test-slow` (CI runs it after `make test`)."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.plan import best_known
from jaxpallet.studies.sweep import RESULTS_FILE


@pytest.mark.slow
def test_default_sweep_reaches_the_targets_up_to_m10(tmp_path):
    """The sweep of experiment=sweep_m under the default limits up to M = 10 (every order an
    anchor: the best preset beside the warm chain, then the pass down), as a user runs it: a
    process of its own, compiled with XLA's default optimisation (make test's -O0 would slow
    its long searches). Every order within the limits, a non-increasing curve, and each
    order the best-known table holds (M = 3, 4, 5, 6, 8, 10) within 0.5% of it on the
    sweep's report grid. The whole range M = 3..600 is `make sweep`'s
    (experiments/results/sweep_full/)."""
    env = {**os.environ, "XLA_FLAGS": ""}
    args = [sys.executable, "-m", "jaxpallet", "experiment=sweep_m", "sweep.stop=10", f"output_dir={tmp_path}"]
    done = subprocess.run(args, capture_output=True, text=True, timeout=1200, env=env)
    assert done.returncode == 0, done.stderr[-2000:]
    recs = {r["M"]: r for r in map(json.loads, (tmp_path / RESULTS_FILE).read_text().splitlines())}
    E = np.array([recs[M]["energy"]["sum"]["total"] for M in range(3, 11)])
    assert np.all(E[1:] <= E[:-1] * (1 + 1e-6)) and "non-increasing: True" in done.stdout + done.stderr
    assert all(recs[M]["feasible"] for M in range(3, 11))
    held = [M for M in range(3, 11) if "best_known" in recs[M]]
    assert held == [3, 4, 5, 6, 8, 10] and all(recs[M]["best_known"]["gap_pct"] < 0.5 for M in held)


@pytest.mark.slow
def test_batched_pallet_side_by_side(robot, tmp_path):
    """planning.warm = false with vmap 2: every transfer by the full search, two side by
    side in one program; the same energies as one after another, to 0.5%."""
    from jaxpallet.cell.transfers import PlanningSpec
    from jaxpallet.spec import from_config

    spec = from_config(jp.PalletSpec, {"layers": 1, "rows": 1, "columns": 2}, "pallet")
    quick = jp.search_spec({"preset": "gradient", "refine": {"sign_widths": [5.0, 0.25], "abs_widths": [5.0, 0.25], "iterations": 40}})
    plan = jp.run_plan(name="pallet", M=8, samples=300, search=quick)
    side = jp.plan_pallet(plan, robot, spec, tmp_path / "a", planning=PlanningSpec(warm=False, chunk=4, vmap=2))
    one = jp.plan_pallet(plan, robot, spec, tmp_path / "b", planning=PlanningSpec(warm=False, chunk=4, vmap=1))
    for a, b in zip(side.moves, one.moves, strict=True):
        assert a.optimum.total == pytest.approx(b.optimum.total, rel=5e-3)


@pytest.mark.slow
def test_best_preset_at_m20_is_near_the_best_known(robot, task):
    entry = best_known.read_table()[best_known.problem_key(robot, task, 20, 1000, jp.limits_spec("none"))]
    assert jp.optimize(robot, task, M=20, limits="none").total <= entry.energy_J * 1.005
