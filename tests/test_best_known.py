"""The best-known energies: every entry is what its saved vector gives, the best preset
reaches the entry of a small problem, and results report their gap to it."""

import importlib.util
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.motion.fourier import make_family
from jaxpallet.plan import best_known
from jaxpallet.reference.numpy_model import FourierFitness

ROOT = Path(__file__).resolve().parent.parent
ENTRIES = sorted(best_known.read_table().values(), key=lambda e: (e.task, e.limits, e.M, e.samples))
LIMITS = {"none": "none", "default": None}
SAMPLED = {(8, 1000), (20, 1000)}
"""The entries ``make test`` re-evaluates (M, samples): every task and limits setting at two
orders; ``make test-slow`` re-evaluates the whole table."""


def test_the_table_holds_twenty_orders_limits_off_and_on():
    for lim in ("none", "default"):
        orders = {e.M for e in ENTRIES if e.task == "paper" and e.limits == lim}
        assert len(orders) >= 20 and min(orders) == 3 and max(orders) == 600, (lim, sorted(orders))
    assert {e.task for e in ENTRIES} >= {"paper", "pallet"}  # heavy: not yet (see the closing note of issue 19)


@pytest.mark.parametrize(
    "entry",
    [pytest.param(e, marks=() if (e.M, e.samples) in SAMPLED else pytest.mark.slow) for e in ENTRIES],
    ids=lambda e: f"{e.task}-{e.limits}-M{e.M}-N{e.samples}",
)
def test_every_entry_reevaluates_to_its_energy(robot, entry):
    """Re-evaluated from its saved vector by the package's energy (run eagerly: nothing to
    compile) to 4e-9, and (tasks without payload) by the independent NumPy model (Kane's
    method) to 1e-8: where a joint's speed passes zero within rounding of a sample, sgn
    there flips with the order of the model's operations, which moves the energy by up to
    4e-9 (M = 16 limits off: the stored 821.583895 J re-evaluates to +1.4e-9, the NumPy
    model to +1.6e-9)."""
    task = jp.load_task(entry.task)
    limits = jp.limits_spec(LIMITS[entry.limits])
    assert entry.key == best_known.problem_key(robot, task, entry.M, entry.samples, limits)
    z = best_known.vector(entry)
    problem = jp.make_problem(robot, task, entry.M, samples=entry.samples, limits=jp.limits_spec("none"))  # the energy alone
    with jax.disable_jit():
        assert float(jp.total_energy(problem, jnp.asarray(z))) == pytest.approx(entry.energy_J, rel=4e-9)
    if float(task.payload) == 0.0:  # the NumPy model carries no payload
        q0, qf = jp.joint_boundary(robot, task)
        family = make_family(entry.M, float(task.duration))
        energy = FourierFitness(robot, family, np.asarray(q0), np.asarray(qf), entry.samples)(z)
        assert energy == pytest.approx(entry.energy_J, rel=1e-8)


def test_propose_only_ever_lowers_an_entry(robot, task, tmp_path):
    path = tmp_path / "best_known.csv"
    z = np.zeros(3 * (2 * 4 - 5))
    limits = jp.limits_spec("none")
    assert best_known.propose(robot, task, 4, 1000, limits, 1000.0, z, "first", path=path)
    assert not best_known.propose(robot, task, 4, 1000, limits, 1001.0, z, "worse", path=path)
    assert best_known.propose(robot, task, 4, 1000, limits, 999.0, z + 0.01, "better", path=path)
    assert not best_known.propose(robot, task, 4, 1000, limits, 999.0 * (1 - 1e-12), z, "rounding", path=path)  # (GAIN)
    [entry] = best_known.read_table(path).values()
    assert (entry.energy_J, entry.method) == (999.0, "better") and np.allclose(best_known.vector(entry, path), 0.01)


@pytest.mark.slow  # an optimize run of a minute with an empty compilation cache: make test-slow
def test_the_best_preset_reaches_the_best_known_energy_of_a_small_problem(robot, task, tmp_path):
    """M = 4, no limits: a gradient path from 3-4-5 ends 0.2% above; the portfolio's CMA-ES
    member finds the basin. The result reports its gap, and results.json keeps it."""
    entry = best_known.read_table()[best_known.problem_key(robot, task, 4, 1000, jp.limits_spec("none"))]
    r = jp.optimize(robot, task, M=4, limits="none", folder=tmp_path)
    assert r.total <= entry.energy_J * 1.001
    assert r.record.gap.best_known_J == entry.energy_J and r.record.gap.gap_pct == pytest.approx(100 * (r.total / entry.energy_J - 1))
    assert jp.load_result(tmp_path).record.gap == r.record.gap


def _ipopt_peer():
    if importlib.util.find_spec("cyipopt") is None:
        pytest.skip("cyipopt is not installed (it builds against Debian's coinor-libipopt-dev: see the Makefile)")
    sys.path.insert(0, str(ROOT / "experiments" / "bench"))
    import ipopt_peer

    return ipopt_peer


@pytest.mark.slow  # a whole job, a peer solver or a browser: make test-slow
def test_the_ipopt_peer_solves_m8(robot, task):
    peer = _ipopt_peer()
    entry = best_known.read_table()[best_known.problem_key(robot, task, 8, 1000, jp.limits_spec("none"))]
    r = peer.solve(robot, task, 8, jp.limits_spec("none"), max_iter=100)
    assert r["feasible"] and r["energy_J"] <= entry.energy_J * 1.005
