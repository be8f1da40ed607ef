"""Long checks of the targets, run with `make test-slow` (not in CI)."""

import json

import numpy as np
import pytest

from jaxpallet.cli import compose_config, run
from jaxpallet.plan.sweep import RESULTS_FILE

BEST_KNOWN_M8 = 855.36  # J: the lowest M = 8 energy found here (CMA-ES, population 100, seed 2; README)


@pytest.mark.slow
def test_default_sweep_reaches_the_targets_up_to_m20(tmp_path):
    """The best preset's sweep (gradient, sweep=fast, under the default limits): E(8) within
    0.5% of the best known M = 8 energy, E(20) at or below the independent gradient check's
    847 J, every order within the limits, and a non-increasing curve."""
    summary = run(compose_config(["experiment=sweep_m", "sweep.stop=20", f"output_dir={tmp_path}"]))
    recs = {r["M"]: r for r in map(json.loads, (tmp_path / RESULTS_FILE).read_text().splitlines())}
    E = np.array([recs[M]["energy"]["sum"]["total"] for M in range(3, 21)])
    assert np.all(E[1:] <= E[:-1] * (1 + 1e-6)) and summary["non_increasing"]
    assert E[8 - 3] <= BEST_KNOWN_M8 * 1.005
    assert E[20 - 3] <= 847.0
    assert all(recs[M]["feasible"] for M in range(3, 21))
