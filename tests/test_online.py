"""The online planner: plans from the default pallet's atlas within its deadline, within the
limits and near the full search; a rejected answer is still served, and learnt off the
caller's path; two basins a node are both offered; the atlas round-trips through its file
and an old one loads; bad input is one line. Tests read a fixture under tests/data, never
experiments/results."""

import dataclasses
import json
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.cell.atlas import atlas_document
from jaxpallet.cell.detour import clears, law_record
from jaxpallet.io.atlas_files import write_atlas
from jaxpallet.model.geometry import CellSpec, clearances
from jaxpallet.model.kinematics import forward_kinematics
from jaxpallet.plan.answer import checked
from jaxpallet.plan.execute import problem_of
from jaxpallet.records import Fallback
from jaxpallet.spec import from_config

PICK = [0.0, 1.9, 1.1, 0.0]
ROOT = Path(__file__).resolve().parent.parent
QUICK = {
    "name": "quick",
    "strategy": "none",
    "refine": {"sign_widths": [5.0, 0.25], "abs_widths": [5.0, 0.25], "iterations": 60, "memory": 30},
}
FIRST = json.loads((ROOT / "tests" / "data" / "online" / "first_move.json").read_text())


@pytest.fixture(scope="module")
def planner(robot):
    return jp.Planner(robot, M=8, atlas="default", search=QUICK)


def test_a_planned_move_is_within_the_limits_near_the_full_search_and_bounded(robot, planner, tmp_path):
    # the online benchmark's first move, against the best preset's energy on it (a fixture, tests/data/online)
    r = planner.plan(FIRST["start"], FIRST["end"], payload=FIRST["payload"], duration=FIRST["duration"])
    info = r.record.search_info
    assert r.feasible and info.started_from.startswith("atlas") and r.record.limits.grid == 8 * 1000 + 2
    assert r.total <= FIRST["best_preset_J"] * 1.005
    assert info.served in ("accepted", "above_prediction") and info.expected_gap_pct is not None
    again = planner.plan(FIRST["start"], FIRST["end"], payload=FIRST["payload"], duration=FIRST["duration"])
    assert again.feasible and again.total <= FIRST["best_preset_J"] * 1.005  # its budget set by the time: not always the same
    assert planner.last.refine_s > 0 and planner.last.deadline_s == 0.15 and planner.last.refine_s <= planner.last.total_s
    # without a deadline the whole schedule runs: the same answer every time
    unbounded = [planner.plan(FIRST["start"], FIRST["end"], payload=FIRST["payload"], deadline_ms=np.inf) for _ in range(2)]
    assert unbounded[0].total == unbounded[1].total <= r.total * 1.001
    assert isinstance(r, jp.Result) and r.coefficients.a.shape == (3, 8)
    rows = r.export(tmp_path / "m.csv", dt=0.004).read_text().splitlines()  # the same Result as optimize's: it exports
    assert len([row for row in rows if not row.startswith("#")]) == 1 + 751


def test_the_atlas_round_trips_through_its_file_and_an_old_one_loads(tmp_path):
    atlas = jp.load_atlas("default")
    assert atlas.basins == 3 and atlas.z.shape == (int(np.prod(atlas.spec.shape)), 3, 3 * (2 * 8 - 5)) and atlas.feasible[:, 0].all()
    e = atlas.energy
    both = np.isfinite(e[:, 1:]) & np.isfinite(e[:, :-1])
    assert np.all(e[:, 1:][both] >= e[:, :-1][both]) and np.isfinite(e[:, 0]).all()  # each node's basins lowest first
    path = atlas.save(tmp_path / "atlas.npz")
    back = jp.load_atlas(path)
    np.testing.assert_array_equal(back.z, atlas.z)
    np.testing.assert_array_equal(back.energy, atlas.energy)
    assert atlas_document(back.spec) == atlas_document(atlas.spec) and back.spec.extra == atlas.spec.extra
    assert back.limits == atlas.limits and back.robot == atlas.robot
    # a file written before atlases kept several basins (z of (nodes, dim)) loads as one basin a node
    meta = {"spec": atlas_document(atlas.spec), "limits": atlas.limits, "robot": atlas.robot}
    old = write_atlas(tmp_path / "old.npz", atlas.z[:, 0], atlas.energy[:, 0], atlas.feasible[:, 0], meta)
    one = jp.load_atlas(old)
    assert one.basins == 1 and one.built_s == 0.0
    np.testing.assert_array_equal(one.z[:, 0], atlas.z[:, 0])


def test_a_rejected_warm_answer_is_still_served_within_the_limits_and_learnt_off_the_path(robot, monkeypatch):
    """Nothing inside plan() runs the full search: with an accept no answer can meet, the
    call still returns a feasible answer, says it was not accepted, and queues the move;
    improve() plans it by the full search, and the same move is then served from it."""
    import jaxpallet.cell.online as online

    # unbudgeted (deadline_ms=inf): every call runs the whole refinement, so what it asserts
    # does not follow the machine's load
    strict = jp.Planner(robot, M=8, atlas="default", search=QUICK, accept=-1.0, deadline_ms=np.inf)
    full_searches = []
    real = online.optimize
    monkeypatch.setattr(online, "optimize", lambda *a, **k: full_searches.append(1) or real(*a, **k))
    r = strict.plan(FIRST["start"], FIRST["end"], payload=FIRST["payload"])
    assert full_searches == [] and r.feasible and r.record.search_info.served == "above_prediction"
    assert strict.pending == 1
    learnt = strict.improve()
    assert full_searches == [1] and strict.pending == 0 and len(strict.learned) == 1 and learnt[0].feasible
    again = strict.plan(FIRST["start"], FIRST["end"], payload=FIRST["payload"])
    assert full_searches == [1] and again.feasible
    # served next time from the better of what it had and what it learnt (a refinement never ends above its start)
    assert again.total <= min(r.total, learnt[0].total) * (1 + 1e-3)


def test_a_move_outside_the_region_is_served_and_flagged(planner):
    r = planner.plan(PICK, [1.2, 1.0, 1.0, 0.0], payload=10.0)
    assert r.feasible and r.record.search_info.served in ("outside", "breaks_limit", "above_prediction")
    assert r.record.search_info.started_from  # the nearest nodes' answers, or a polynomial path


def test_two_basins_of_a_node_are_both_offered_and_the_lower_is_kept(robot, planner):
    """An atlas whose nodes hold two answers each (a perturbed one as basin 0, the packaged
    one as basin 1): both are offered as their own candidates, and the lower is kept."""
    atlas = jp.load_atlas("default")
    best = dataclasses.replace(atlas, z=atlas.z[:, :1], energy=atlas.energy[:, :1], feasible=atlas.feasible[:, :1])
    other = best.z + 0.02 * np.sin(np.arange(atlas.z.shape[-1]))
    two = dataclasses.replace(
        best,
        z=np.concatenate([other, best.z], axis=1),
        energy=np.concatenate([best.energy + 50.0, best.energy], axis=1),
        feasible=np.concatenate([best.feasible, best.feasible], axis=1),
    )
    assert two.basins == 2
    task = jp.task_from_config({"start": FIRST["start"], "end": FIRST["end"], "duration": 3.0, "payload": FIRST["payload"]})
    sources = [c.source for c in two.candidates(task, 8)[0]]
    assert any(s.endswith("basin 0") for s in sources) and any(s.endswith("basin 1") for s in sources)
    r = jp.Planner(robot, M=8, atlas=two, search=QUICK, candidates=8).plan(FIRST["start"], FIRST["end"], payload=FIRST["payload"])
    one = planner.plan(FIRST["start"], FIRST["end"], payload=FIRST["payload"])
    assert r.feasible and r.total <= one.total * 1.002


@pytest.mark.slow  # an end-to-end run (a process of its own, or a whole job): make test-slow
def test_an_atlas_build_resumes_and_keeps_distinct_basins(robot, tmp_path):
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
    atlas = jp.build_atlas(robot, spec, search=QUICK, folder=tmp_path, basins=2)
    again = jp.build_atlas(robot, spec, search=QUICK, folder=tmp_path, basins=2, progress=lines.append)
    assert any("2 of 2 nodes read back" in line for line in lines)
    np.testing.assert_array_equal(again.z, atlas.z)
    assert atlas.z.shape[:2] == (2, 2) and np.isfinite(atlas.energy[:, 0]).all()
    assert np.all(np.diff(atlas.energy, axis=1)[np.isfinite(atlas.energy[:, 1])] >= 0)  # lowest first
    r = jp.Planner(robot, atlas=atlas, search=QUICK, accept=1.0).plan(PICK, [1.9, 0.0, 1.2, 0.0], payload=0.0)
    assert r.record.search_info.started_from.startswith("atlas") and r.feasible


@pytest.mark.slow  # an end-to-end run (a process of its own, or a whole job): make test-slow
def test_an_atlas_fills_the_nodes_off_its_searched_lattice_from_it(robot, tmp_path):
    """With ``searched``, only the lattice's nodes run the full search; a node between them
    is served from their atlas, its answers refined (lower than the interpolation it
    started from, as low as the full search there), and an interrupted build resumes."""
    region = {"start_low": PICK[:3], "start_high": PICK[:3], "end_low": [1.8, 0.0, 1.2], "end_high": [2.0, 0.0, 1.2]}
    spec = from_config(jp.AtlasSpec, {**region, "points": [1, 1, 1, 3, 1, 1, 1], "searched": [1, 1, 1, 2, 1, 1, 1]}, "atlas")
    lattice, index = spec.lattice()
    assert lattice.points == (1, 1, 1, 2, 1, 1, 1) and index.tolist() == [0, 2]
    built = []
    atlas = jp.build_atlas(robot, spec, search=QUICK, folder=tmp_path, basins=2, progress=built.append)
    assert any("3/3 nodes (filled)" in line for line in built)
    assert atlas.z.shape[:2] == (3, 2) and atlas.feasible[:, 0].all()
    task = jp.task_from_config({"start": PICK, "end": [1.9, 0.0, 1.2, 0.0], "duration": 3.0, "payload": 0.0})
    coarse = dataclasses.replace(atlas, spec=lattice, z=atlas.z[index], energy=atlas.energy[index], feasible=atlas.feasible[index])
    start, _ = coarse.candidates(task, 1)
    plan = jp.run_plan(M=8, samples=1000, limits="default")
    interpolated = checked(plan, problem_of(plan, robot, task), start[0].z).total
    alone = jp.optimize(robot, task, M=8, search=QUICK, samples=1000)
    assert atlas.energy[1, 0] < interpolated and atlas.energy[1, 0] <= alone.total * 1.001
    (tmp_path / "nodes" / "node_00001.npz").unlink()  # the fill node lost: a rerun fills it again, the same
    lines = []
    again = jp.build_atlas(robot, spec, search=QUICK, folder=tmp_path, basins=2, progress=lines.append)
    assert any("2 of 3 nodes read back" in line for line in lines)
    np.testing.assert_allclose(again.z, atlas.z, rtol=0, atol=1e-12)


def test_an_atlas_grid_takes_extra_values_and_interpolates_across_them(robot):
    """An extra grid value (a kink of the energy, e.g. a level move) is a node of its own:
    a move there predicts that node's energy exactly; between uneven values the weights are
    linear in the coordinate; the extra node is filled, not searched."""
    region = {"start_low": PICK[:3], "start_high": PICK[:3], "end_low": [1.8, 0.0, 1.2], "end_high": [2.0, 0.0, 1.2]}
    one = {**region, "points": [1, 1, 1, 2, 1, 1, 1]}
    spec = from_config(jp.AtlasSpec, {**one, "extra": [None, None, None, [1.85], None, None, None]}, "atlas")
    assert spec.shape == (1, 1, 1, 3, 1, 1, 1) and spec.axes()[3].tolist() == [1.8, 1.85, 2.0]
    lattice, index = spec.lattice()
    assert lattice.extra is None and lattice.points == (1, 1, 1, 2, 1, 1, 1) and index.tolist() == [0, 2]
    energy = np.array([[1000.0], [900.0], [1300.0]])
    atlas = jp.Atlas(spec, np.zeros((3, 1, 33)), energy, np.ones((3, 1), bool), {}, "")
    at = lambda x: jp.task_from_config({"start": PICK, "end": [x, 0.0, 1.2, 0.0], "duration": 3.0, "payload": 0.0})
    assert atlas.candidates(at(1.85), 1)[1] == pytest.approx(900.0, abs=1e-9)
    assert atlas.candidates(at(1.9), 1)[1] == pytest.approx(900.0 + (1.9 - 1.85) / 0.15 * 400.0, abs=1e-9)
    assert atlas.candidates(at(1.82), 1)[1] == pytest.approx(1000.0 - 0.02 / 0.05 * 100.0, abs=1e-9)
    with pytest.raises(jp.ConfigError, match=r"^atlas\.extra = .*the end X value 2 must lie inside \(1\.8, 2\) and off its even grid$"):
        from_config(jp.AtlasSpec, {**one, "extra": [None, None, None, [2.0], None, None, None]}, "atlas")


def test_a_searched_stride_that_misses_the_grid_s_edge_is_one_line():
    bad = {"start_low": PICK[:3], "start_high": PICK[:3], "end_low": [1.8, 0.0, 1.2], "end_high": [2.0, 0.0, 1.2]}
    with pytest.raises(jp.ConfigError, match=r"^atlas\.searched = .*the end X stride 2 does not divide its 4 points' 3 intervals") as err:
        from_config(jp.AtlasSpec, {**bad, "points": [1, 1, 1, 4, 1, 1, 1], "searched": [1, 1, 1, 2, 1, 1, 1]}, "atlas")
    assert "\n" not in str(err.value)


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


def test_a_missing_or_corrupt_atlas_is_one_line(robot, tmp_path, cli):
    with pytest.raises(jp.DataFileError, match=r"nope\.npz: no such atlas file$"):
        jp.Planner(robot, atlas=tmp_path / "nope.npz")
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not an npz at all")
    with pytest.raises(jp.DataFileError, match=r"bad\.npz: not a jaxpallet atlas"):
        jp.load_atlas(bad)
    status = cli("experiment=pallet", f"planning.atlas={bad}", f"output_dir={tmp_path / 'out'}")
    assert status == (2, [f"error: {bad}: not a jaxpallet atlas (not an .npz file)"])


def test_the_background_worker_stops_on_close_and_leaves_the_queue(robot, monkeypatch):
    """close() (or leaving a with block) stops the worker after the move in flight; the
    moves still queued stay queued for improve()."""
    import threading
    import time

    started, release, done = threading.Event(), threading.Event(), []

    def learn(self, task):  # a stand-in for the full search: holds until released
        started.set()
        release.wait(5.0)
        done.append(task)

    monkeypatch.setattr(jp.Planner, "learn_move", learn)
    with jp.Planner(robot, M=8, background=True, search=QUICK) as planner:
        worker = planner._worker
        planner.queue.put("first")
        assert started.wait(5.0)  # the worker took the first move
        planner.queue.put("second")
        planner.queue.put("third")
        closing = threading.Thread(target=planner.close)
        closing.start()
        time.sleep(0.1)
        assert worker.is_alive()  # it finishes the move in flight
        release.set()
        closing.join(5.0)
    assert not worker.is_alive() and done == ["first"]
    assert planner.pending == 2 and [planner.queue.get_nowait() for _ in range(2)] == ["second", "third"]
    planner.close()  # idempotent


@pytest.fixture(scope="module")
def stacked(robot):
    """The default pattern's loaded transfer to the 7th case of layer 4, with its cell: the
    stack of three layers below it and six cases beside it (its 3-4-5 path runs through them)."""
    spec = from_config(jp.PalletSpec, {"layers": 4}, "pallet")
    moves = jp.transfers(robot, spec, from_config(CellSpec, {}, "cell"))[0]
    return next(m for m in moves if m.key == "L04-C07-loaded")


def _nearest_approach(robot, r, cell) -> float:
    """The least clearance (m) of the carried case to the cell along a Result's motion, 2 ms apart."""
    q = np.asarray(r.motion(np.linspace(0.0, float(r.task.duration), 1501)).q)
    tool = np.asarray(jax.vmap(lambda x: forward_kinematics(robot, x))(jnp.asarray(q)))[:, :3]
    arrays = cell.arrays()
    each = jax.vmap(lambda p, y: clearances(arrays, (p[0], p[1], p[2]), y, exact=True))(jnp.asarray(tool), jnp.asarray(q[:, 0] + q[:, 3]))
    return float(np.min(np.asarray(each)))


@pytest.mark.slow  # two planners' first calls with a cell (its programs and fixes compiled): over a minute at -O0
def test_an_online_call_with_the_stack_clears_it_and_else_returns_a_law_that_does(robot, stacked, tmp_path):
    m, cell = stacked, stacked.cell
    move = (m.task.start, m.task.end)
    planner = jp.Planner(robot, M=8, atlas="default", deadline_ms=np.inf, learn=False)
    r = planner.plan(*move, payload=float(m.task.payload), duration=float(m.task.duration), obstacles=cell)
    assert r.feasible and clears(r.record) and r.record.search_info.fallback is Fallback.NONE and r.law == "fourier"
    assert _nearest_approach(robot, r, cell) >= cell.margin * (1 - 2e-3)
    # a refinement far too short to leave the cell-free start's path through the stack: the
    # 3-4-5 law lifted until it clears, within the limits (its Result follows the detour)
    short = dataclasses.replace(jp.load_refine("online_cell"), iterations=1, al_rounds=1, sign_widths=(0.05,), abs_widths=(0.05,))
    lazy = jp.Planner(robot, M=8, atlas="default", refine_cell=short, deadline_ms=np.inf, learn=False)
    r = lazy.plan(*move, payload=float(m.task.payload), duration=float(m.task.duration), obstacles=cell)
    info = r.record.search_info
    assert r.feasible and clears(r.record) and info.fallback is Fallback.POLYNOMIAL and info.served == "above_prediction"
    assert r.law == "poly345" and r.plan.detour > 0 and info.started_from == f"poly345 +{r.plan.detour:.2f} m"
    assert _nearest_approach(robot, r, cell) >= cell.margin * (1 - 2e-3)
    plain = law_record(r.plan, robot, m.task, cell, "poly345")
    assert not clears(plain) and r.total > plain.total  # the law itself runs through the stack; the detour costs energy
    assert r.coefficients.shape == (4, 7)  # the 3-4-5 law's and its bump's, t⁰ … t⁶
    t = np.linspace(0.0, float(m.task.duration), 7)
    powers = np.vander(t, 7, increasing=True)  # the coefficients give the motion the controller gets: the lifted one
    np.testing.assert_allclose(powers @ r.coefficients.T, np.asarray(r.motion(t).q), atol=1e-9)
    rows = [line for line in r.export(tmp_path / "lifted.csv", dt=0.5).read_text().splitlines() if not line.startswith("#")]
    exported = np.array([[float(v) for v in row.split(",")[1:5]] for row in rows[1:]])
    np.testing.assert_allclose(exported, np.asarray(r.motion(t).q), atol=1e-9)
