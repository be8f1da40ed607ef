"""Pallet patterns, pick-and-place cycles, batched planning and the time-energy trade-off."""

from __future__ import annotations

import cmath
import csv
import dataclasses
import math
import subprocess
import sys

import jax.numpy as jnp
import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.cell.pallet import Move, retime, vertical_segments
from jaxpallet.cell.serve import Served
from jaxpallet.cell.transfers import PlanningSpec
from jaxpallet.model.cycle import line_motion
from jaxpallet.model.pallet import approach
from jaxpallet.plan.batch import plan_batch
from jaxpallet.report.pallet import move_row, totals
from jaxpallet.spec import from_config
from jaxpallet.studies.time_energy import speed_bound


def pallet(**settings) -> jp.PalletSpec:
    return from_config(jp.PalletSpec, settings, "pallet")


@pytest.fixture(scope="module")
def quick_plan() -> jp.RunPlan:
    """The gradient preset cut to two short stages: what batching must not change holds
    for any schedule, and this one keeps the tests quick."""
    spec = jp.load_search("gradient")
    refine = dataclasses.replace(spec.refine, sign_widths=(5.0, 0.25), abs_widths=(5.0, 0.25), iterations=40)
    spec = dataclasses.replace(spec, refine=refine)
    return jp.run_plan(name="pallet", M=8, samples=300, search=spec)


def test_default_pattern_is_reachable_and_realistic(robot):
    spec = pallet()
    moves, skipped = jp.transfers(robot, spec)
    assert (spec.layers, spec.rows * spec.columns) == (5, 8) and len(moves) == 80 and not skipped
    assert [m.leg for m in moves[:2]] == ["loaded", "return"] and float(moves[0].task.payload) == 20.0
    assert float(moves[1].task.payload) == 0.0
    # the layer fills the EUR pallet's 1.2 m x 0.8 m: 4 x 0.3 m by 2 x 0.4 m
    layer = np.asarray([p.pose for p in jp.placements(spec)[:8]])
    assert np.ptp(layer[:, 0]) + 0.3 == pytest.approx(1.2) and np.ptp(layer[:, 1]) + 0.4 == pytest.approx(0.8)


def test_expansion_puts_each_case_where_the_config_says():
    cases = [[0.2, -0.1, 0.0], [-0.3, 0.25, 90.0], [0.0, 0.3, 45.0]]
    spec = pallet(origin=[1.7, -0.2, 0.12], yaw=30.0, case=[0.4, 0.3, 0.2], layers=3, cases=cases, alternate_yaw=90.0)
    got = jp.placements(spec)
    assert [(p.layer, p.case) for p in got] == [(k, i) for k in (1, 2, 3) for i in (1, 2, 3)]
    for p in got:
        x, y, yaw = cases[p.case - 1]
        turn = math.radians(90.0) if p.layer % 2 == 0 else 0.0
        w = complex(1.7, -0.2) + cmath.exp(1j * math.radians(30.0)) * cmath.exp(1j * turn) * complex(x, y)
        expected = [w.real, w.imag, 0.12 + 0.2 * p.layer]
        assert np.allclose(p.pose[:3], expected, atol=1e-9, rtol=0.0)
        phi = math.radians(30.0 + yaw) + turn
        assert abs(cmath.exp(1j * p.pose[3]) - cmath.exp(1j * phi)) < 1e-9


def test_grid_rows_and_columns_with_turned_cases():
    spec = pallet(layers=1, rows=2, columns=3, case=[0.5, 0.2, 0.3], case_yaw=90.0, origin=[2.0, 0.0, 0.1], alternate_yaw=0.0)
    poses = np.asarray([p.pose for p in jp.placements(spec)])
    # turned 90 degrees a case is 0.2 m along x and 0.5 m along y
    assert np.allclose(sorted(set(np.round(poses[:, 0], 12))), [1.8, 2.0, 2.2])
    assert np.allclose(sorted(set(np.round(poses[:, 1], 12))), [-0.25, 0.25])
    assert np.allclose(poses[:, 2], 0.4) and np.allclose(poses[:, 3], math.pi / 2)


@pytest.mark.parametrize(
    "settings, named",
    [
        ({"case": [0.4, -0.3, 0.25]}, "pallet.case"),
        ({"layers": 0}, "pallet.layers = 0"),
        ({"case_mass": 130.0}, "pallet.case_mass = 130"),
        ({"cycle": {"approach": -0.1}}, "pallet.cycle.approach"),
        ({"cases": [[0.1, 0.2]]}, "pallet.cases"),
        ({"unknown": 1}, "pallet.unknown"),
    ],
)
def test_bad_pattern_values_are_named(settings, named):
    with pytest.raises(jp.ConfigError, match=named.replace(".", r"\.")) as err:
        pallet(**settings)
    assert "\n" not in str(err.value)


def test_unreachable_place_is_named_or_skipped(robot):
    far = pallet(origin=[2.9, 0.0, 0.15], layers=1, rows=1, columns=2, case_yaw=0.0)
    with pytest.raises(jp.UnreachablePoseError, match=r"pallet layer 1, case 2: place pose \(X, Y, Z, Φ\) = \(3\.1") as err:
        jp.transfers(robot, far)
    assert "\n" not in str(err.value)
    some = pallet(origin=[2.75, 0.0, 0.15], layers=1, rows=1, columns=2, case=[0.3, 0.3, 0.25], case_yaw=0.0, skip_unreachable=True)
    moves, skipped = jp.transfers(robot, some)
    assert len(skipped) == 1 and "layer 1, case 2" in skipped[0] and {m.placement.case for m in moves} == {1}


def test_cli_names_a_bad_pallet_value(cli, tmp_path):
    status, lines = cli("experiment=pallet", "pallet.case_mass=150", f"output_dir={tmp_path}")
    assert status == 2 and len(lines) == 1 and "pallet.case_mass = 150" in lines[0] and "120" in lines[0]


def test_vertical_segments_stay_vertical_and_join_at_rest(robot):
    spec = pallet()
    place = jp.placements(spec)[-1]  # the top layer: the highest reach
    for name, seg in vertical_segments(robot, spec, place, 0.9).items():
        assert seg.off_vertical_m < 1e-3, name
        assert np.isfinite(float(seg.energy.paper)) and float(seg.energy.paper) > 0.0, name  # the pick point lies on x = 0
    p0, p1 = jnp.asarray(place.pose), jnp.asarray(approach(place.pose, 0.3))
    for law in ("poly345", "poly4567"):
        t = jnp.linspace(0.0, 0.6, 2001)
        m = line_motion(robot, p0, p1, jnp.asarray(0.6), t, law)
        tool = np.asarray(jp.forward_kinematics(robot, m.q))
        assert np.max(np.hypot(tool[:, 0] - place.pose[0], tool[:, 1] - place.pose[1])) < 1e-3
        assert np.allclose(tool[[0, -1], 2], [place.pose[2], place.pose[2] + 0.3], atol=1e-12)
        ends = np.asarray(jnp.stack([m.qd[0], m.qd[-1], m.qdd[0], m.qdd[-1]]))
        assert np.max(np.abs(ends)) < 1e-9
        assert np.allclose(np.asarray(m.q[-1]), np.asarray(jp.inverse_kinematics(robot, p1)), atol=1e-12)
        # the joint-space derivatives are those of the path: finite differences of each agree with the next
        dt = float(t[1] - t[0])
        for lower, higher, scale in (("q", "qd", 1.0), ("qd", "qdd", 1.0), ("qdd", "jerk", 10.0)):
            fd = np.gradient(np.asarray(getattr(m, lower)), dt, axis=0)
            assert np.max(np.abs(fd[5:-5] - np.asarray(getattr(m, higher))[5:-5])) < 1e-4 * scale, higher


def test_payload_changes_the_loaded_transfer_and_not_the_return(robot, quick_plan):
    light, heavy = (jp.transfers(robot, pallet(layers=1, rows=1, columns=1, case_mass=m))[0] for m in (10.0, 60.0))
    energies = {}
    for name, moves in (("light", light), ("heavy", heavy)):
        rows = []
        for m in moves:
            base = [jp.optimize(robot, m.task, law=law, limits="none").record for law in ("poly345", "poly4567")]
            rows.append(move_row(Move(m, base[0], base[0], base[1])))
        energies[name] = {r["leg"]: r["energy_345_J"] for r in rows}
    assert energies["heavy"]["loaded"] > energies["light"]["loaded"] + 20.0
    assert energies["heavy"]["return"] == energies["light"]["return"]


@pytest.mark.slow  # a minute or more with an empty compilation cache: make test-slow
def test_batched_moves_equal_the_same_moves_planned_alone(robot, quick_plan):
    spec = pallet(layers=2, rows=1, columns=2)
    moves = [m for m in jp.transfers(robot, spec)[0] if m.leg == "loaded"]
    moves = moves[:2]
    batched = plan_batch(quick_plan, robot, [m.task for m in moves], batch_size=1)
    for m, (record, _) in zip(moves, batched, strict=True):
        alone = jp.optimize(robot, m.task, M=8, search=quick_plan.search, samples=300)
        assert record.total == pytest.approx(alone.total, rel=5e-3), m.key
        assert record.feasible and record.total < record.search_info.start_energy
        # the transfer starts and ends at rest at the approach points, where the vertical segments stop
        assert record.boundary_error < 1e-9


@pytest.mark.slow  # a whole job or a compile-heavy run of its own: make test-slow
def test_pallet_plan_warm_starts_resumes_and_reports_every_accounting(robot, quick_plan, tmp_path):
    """Without an atlas the first transfer of each leg is a full search and each later one
    starts from the nearest transfer of its leg planned before; a rerun reads them back."""
    spec = pallet(layers=1, rows=1, columns=2)
    first = jp.plan_pallet(quick_plan, robot, spec, tmp_path, planning=PlanningSpec(atlas=None))
    starts = [m.optimum.search_info.started_from for m in first.moves]
    assert starts[0].endswith("full search (the first move of its leg)") and starts[1].endswith("full search (the first move of its leg)")
    assert starts[2:] == ["L01-C01-loaded (the nearest move planned before)", "L01-C01-return (the nearest move planned before)"]
    assert all(m.optimum.feasible for m in first.moves)
    lines = []
    again = jp.plan_pallet(quick_plan, robot, spec, tmp_path, planning=PlanningSpec(atlas=None), progress=lines.append)
    assert any("4 of 4 transfers read back" in line for line in lines)
    assert [m.optimum.total for m in again.moves] == [m.optimum.total for m in first.moves]
    rows = [move_row(m) for m in first.moves]
    t = totals(rows, first.segments)
    for a in ("paper", "shared_bus", "regenerative"):
        cycle = t[a]["pallet_J"]
        assert cycle["opt"] < cycle["345"] < cycle["4567"]
        assert t[a]["pallet_kWh"]["opt"] == pytest.approx(cycle["opt"] / 3.6e6)
    segs = sum(float(s.energy.paper) for seg in first.segments.values() for s in seg.values())
    transfers_opt = sum(r["energy_opt_J"] for r in rows)
    assert t["paper"]["pallet_J"]["opt"] == pytest.approx(transfers_opt + segs)


def test_retime_is_the_best_choice_under_the_budget():
    rng = np.random.default_rng(3)
    candidates = {}
    for i in range(5):
        T = np.array([2.4, 2.7, 3.0, 3.45, 3.9])
        a, b = rng.uniform(200, 400), rng.uniform(1500, 3000)
        candidates[f"m{i}"] = [(float(t), float(a + b / t**2), True) for t in T]
    budget = 15.5
    pick, lam = retime(candidates, budget)
    total_T = sum(candidates[k][i][0] for k, i in pick.items())
    total_E = sum(candidates[k][i][1] for k, i in pick.items())
    assert total_T <= budget and lam > 0
    # brute force over every combination (5^5)
    import itertools

    best = min(
        sum(candidates[k][i][1] for k, i in zip(candidates, combo, strict=True))
        for combo in itertools.product(range(5), repeat=5)
        if sum(candidates[k][i][0] for k, i in zip(candidates, combo, strict=True)) <= budget
    )
    assert total_E <= best * 1.01  # the relaxation's duality gap on a discrete grid is small
    with pytest.raises(jp.ConfigError, match="shorter than the shortest feasible plan"):
        retime(candidates, 5.0)


def test_speed_bound_is_the_mean_speed_bound(robot, task):
    q0, qf = jp.joint_boundary(robot, task)
    n, w = np.asarray(robot.drive.gear_ratio), np.asarray(robot.limits.motor_max_speed)
    T = speed_bound(robot, task)
    assert T == pytest.approx(max(abs(float(qf[j] - q0[j])) * n[j] / w[j] for j in range(3)), rel=1e-12)
    # the 3-4-5 law's peak speed is 1.875 x its mean: at 1.875 T_bound it just reaches the motor's maximum speed
    assert T < 3.5


def test_cycle_spec_defaults():
    c = from_config(jp.CycleSpec, {}, "pallet.cycle")
    assert (c.approach, c.lift, c.transfer, c.lower) == (0.30, 0.6, 3.0, 0.6)


QUICK_CLI = [
    "search=gradient", "search.refine.iterations=30", "search.refine.sign_widths=[1.0]", "search.refine.abs_widths=[1.0]",
    "trajectory.samples=300", "pallet.layers=1", "pallet.rows=1", "pallet.columns=2", "planning.atlas=default",
]  # fmt: skip


@pytest.mark.slow  # an end-to-end run (a process of its own, or a whole job): make test-slow
def test_pallet_experiment_writes_its_files_and_resumes(tmp_path):
    """The command writes the first answer and leaves its improvement to a process of its
    own, which writes the files again (every move as low as its first answer or lower); the
    same command again reads every move back."""
    import json

    from jaxpallet.jobs import background

    args = [sys.executable, "-m", "jaxpallet", "experiment=pallet", *QUICK_CLI, f"output_dir={tmp_path}"]
    first = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert first.returncode == 0, first.stderr[-2000:]
    assert "4/4 transfers planned" in first.stdout and "| paper |" in first.stdout and "(the first answer)" in first.stdout
    assert "improving it in the background (pid" in first.stdout and background.status(tmp_path)["state"] in ("running", "done")
    moves_csv = lambda: (tmp_path / "moves.csv").read_text().splitlines()
    energies = lambda: {(r["layer"], r["case"], r["leg"]): float(r["energy_opt_J"]) for r in csv.DictReader(moves_csv())}
    answered = energies()
    assert json.loads((tmp_path / "pallet.json").read_text())["stage"].startswith("first answer")
    assert background.wait(tmp_path, timeout=600)["state"] == "done", (tmp_path / "background" / "log.txt").read_text()[-2000:]
    improved = json.loads((tmp_path / "pallet.json").read_text())
    assert improved["stage"] == "improved" and "(improved: " in (tmp_path / "background" / "log.txt").read_text()
    rows = energies()
    assert rows.keys() == answered.keys() and all(rows[k] <= answered[k] for k in rows)
    assert sum(rows[k] < answered[k] for k in rows) <= len(improved["improved"]) <= len(rows)  # (moves.csv rounds to a µJ)
    for name in ("moves.csv", "pallet.json", "pallet_top.png", "pallet_layers.png", "pallet_3d.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    lines = (tmp_path / "moves.csv").read_text().splitlines()
    assert lines[0].startswith("layer,case,leg,X0_m") and "started_from,planning_s,clearance_opt_m" in lines[0] and len(lines) == 5
    # experiment=pallet has a cell: every transfer keeps the margin from the board, the conveyor and the cases placed before
    rows = list(csv.DictReader(lines))
    assert all(float(r["clearance_opt_m"]) >= 0.05 * (1 - 1e-3) and r["collides_opt"] == "false" for r in rows)
    # the second return leaves a complete layer: its two cases are one box, "layer 1"
    assert [r["closest_opt"] for r in rows if r["leg"] == "return"][1] in ("layer 1", "conveyor")
    assert all(r["energy_free_J"] and float(r["price_of_clearance_pct"]) > -1.0 for r in rows)
    # every move says how it started: the same move without the cell, the atlas, a move planned before, or why the full search ran
    started = [row["started_from"] for row in csv.DictReader(lines)]
    known = ("without the cell", "the nearest move planned before", "full search", "poly345", "poly4567")
    assert all(s.startswith("atlas") or any(k in s for k in known) for s in started), started
    assert any("without the cell" in s for s in started)
    import json

    doc = json.loads((tmp_path / "pallet.json").read_text())
    assert set(doc["totals"]) >= {"paper", "shared_bus", "regenerative", "per_layer_J", "collisions", "worst_clearance_m"}
    assert len(doc["moves"]) == 4 and doc["cell"]["margin"] == 0.05 and doc["totals"]["collisions"]["opt"] == []
    again = subprocess.run([*args, "planning.background=false"], capture_output=True, text=True, timeout=600)
    assert again.returncode == 0 and again.stdout.count("4 of 4 transfers read back") == 2  # the first answer, the improvement


@pytest.mark.slow
def test_a_rejected_transfer_is_served_afresh_and_keeps_the_better_answer(robot, quick_plan, tmp_path):
    """With ``accept = 0`` the warm-start rule rejects every served answer above the atlas's
    prediction; with the fast planning (``experiment=pallet_fast``: fresh, no full search)
    each such move is served again by the fresh continuation from the polynomial paths,
    side by side, and keeps the better answer: never above what the same warm serving
    gives without the fresh stage."""
    spec = pallet(layers=1, rows=1, columns=2)
    strict = PlanningSpec(atlas="default", return_atlas="default", accept=0.0, refined=1, rounds=0, fresh=True, improve=False)
    lines = []
    fresh = jp.plan_pallet(quick_plan, robot, spec, tmp_path / "fresh", planning=strict, progress=lines.append)
    plain = jp.plan_pallet(quick_plan, robot, spec, tmp_path / "plain", planning=dataclasses.replace(strict, fresh=False))
    started = [m.optimum.search_info.started_from for m in fresh.moves]
    assert any("served afresh" in line for line in lines) and not any("full search" in s for s in started)
    assert all(m.optimum.feasible for m in fresh.moves)
    for a, b in zip(fresh.moves, plain.moves, strict=True):
        assert a.optimum.total <= b.optimum.total * (1 + 1e-12), a.transfer.key
    again = [s for s, m in zip(started, fresh.moves, strict=True) if "fresh continuation" in s]
    assert all(s.startswith(("poly345: fresh continuation (", "poly4567: fresh continuation (")) for s in again)
    # planning.doubt = 0: every accepted answer below its prediction is served afresh too, and keeps the better answer
    trusting = dataclasses.replace(strict, accept=1.0, fresh=False)
    lines.clear()
    doubting = jp.plan_pallet(
        quick_plan, robot, spec, tmp_path / "doubt", planning=dataclasses.replace(trusting, doubt=0.0), progress=lines.append
    )
    trusted = jp.plan_pallet(quick_plan, robot, spec, tmp_path / "trust", planning=trusting)
    below = {m.transfer.key for m in trusted.moves if m.optimum.search_info.expected_gap_pct < 0}
    for a, b in zip(doubting.moves, trusted.moves, strict=True):
        assert a.optimum.total <= b.optimum.total * (1 + 1e-12), a.transfer.key
        assert "below the atlas's prediction" not in a.optimum.search_info.started_from or a.transfer.key in below
    assert any(f"served afresh ({len(below)} of them more than 0% below" in line for line in lines) == bool(below)


@pytest.mark.slow
def test_retimed_pallet_keeps_the_time_budget_and_saves_energy(robot, quick_plan, tmp_path):
    spec = pallet(layers=1, rows=1, columns=2, retime="energy_per_cycle_time")
    out = jp.plan_pallet(quick_plan, robot, spec, tmp_path)
    energy = lambda result: sum(m.optimum.total for m in result.moves)
    duration = lambda result: sum(float(m.transfer.task.duration) for m in result.moves)
    assert duration(out) <= 4 * 3.0 + 1e-9 and out.retime.budget_s == 12.0
    plain = jp.plan_pallet(quick_plan, robot, pallet(layers=1, rows=1, columns=2), tmp_path)
    # the plain plan (every move at T) is one of the choices; the relaxation may miss it only by its duality gap
    assert energy(out) <= 1.01 * energy(plain)
    tight = jp.plan_pallet(quick_plan, robot, dataclasses.replace(spec, transfer_time=10.8), tmp_path)  # candidates read back
    assert duration(tight) <= 10.8 + 1e-9
    assert energy(tight) > energy(out)  # a second less for the pallet costs energy
    assert tight.retime.multiplier_J_per_s > 0


def test_a_transfer_is_read_back_only_under_the_same_atlas_refinement_and_accept(robot, quick_plan, tmp_path):
    """A move's fingerprint covers everything that changes its answer: a rebuilt atlas (its
    bytes, not its path), another warm refinement or ``accept`` replans it; the same
    settings read it back."""
    from jaxpallet.cell.atlas import PACKAGED
    from jaxpallet.cell.transfers import PlanningSpec, transfer_fingerprints

    moves = jp.transfers(robot, pallet(layers=1, rows=1, columns=2))[0][:2]
    atlas = tmp_path / "atlas.npz"
    atlas.write_bytes(PACKAGED.read_bytes())
    base = PlanningSpec(atlas=str(atlas))
    fps = lambda planning: transfer_fingerprints(quick_plan, robot, moves, planning)
    same = fps(PlanningSpec(atlas=str(atlas)))
    assert same == fps(base) and len(set(same.values())) == len(moves)  # one per move
    assert fps(dataclasses.replace(base, atlas="default")) == same  # the same bytes, another path
    changed = [
        dataclasses.replace(base, accept=0.01),
        dataclasses.replace(base, refine=jp.RefineSpec(iterations=7)),
        dataclasses.replace(base, atlas=None),
        dataclasses.replace(base, warm=False),
        dataclasses.replace(base, doubt=0.005),
    ]
    for planning in changed:
        assert all(fps(planning)[k] != same[k] for k in same), planning
    atlas.write_bytes(PACKAGED.read_bytes() + b"\0")  # a rebuilt atlas at the same path
    assert all(fps(base)[k] != same[k] for k in same)


def test_a_transfer_sees_the_stack_as_it_stands_its_complete_layers_as_one_box(robot):
    """Each transfer's obstacles: the board and conveyor, then the stack as it stands
    (complete layers one box, merged where they share a footprint, the cases of the layer
    being built one by one), the same whether the layers' boxes are found anew or reused."""
    from jaxpallet.model.geometry import CellSpec
    from jaxpallet.model.pallet import stack_obstacles

    spec = pallet(layers=3)
    moves = jp.transfers(robot, spec, from_config(CellSpec, {}, "cell"))[0]
    placed = {m.key: [p for p in jp.placements(spec) if (p.layer, p.case) <= (m.placement.layer, m.placement.case)] for m in moves}
    for m in moves:
        mine = placed[m.key] if m.leg == "return" else placed[m.key][:-1]
        names = [b.name for b in m.cell.obstacles]
        assert names[:2] == ["pallet board", "conveyor"] and list(m.cell.obstacles[2:]) == stack_obstacles(spec, mine), m.key
    last = [b.name for b in moves[-1].cell.obstacles[2:]]  # the last return: two complete layers below, one complete now
    assert last == ["layers 1-3"] and len(moves[-2].cell.obstacles) == 2 + 1 + 7  # the last loaded move: layers 1-2, 7 cases


def test_each_move_keeps_the_better_of_its_first_answer_and_its_improvement(robot, quick_plan):
    """``better_of``: a move keeps the answer within the limits first, then the lower
    energy (a tie keeps the first answer); its answer without the cell the better of its
    two; the improved keys are the moves whose improvement stands."""
    from jaxpallet.cell.detour import law_record
    from jaxpallet.cell.pallet import PalletPlan, better_of

    moves = jp.transfers(robot, pallet(layers=1, rows=1, columns=2))[0][:3]
    laws = {m.key: [law_record(quick_plan, robot, m.task, None, law) for law in ("poly345", "poly4567")] for m in moves}
    assert all(a.total < b.total and a.feasible and b.feasible for a, b in laws.values())  # 3-4-5 costs less than 4-5-6-7
    low = laws[moves[2].key][0]
    broken = dataclasses.replace(low, limits=dataclasses.replace(low.limits, tolerance=-1.0))  # every ratio over 1 + tolerance
    assert not broken.feasible and broken.total < laws[moves[2].key][1].total
    as_move = lambda m, opt, free: Move(m, opt, *laws[m.key], free=free)
    first = [as_move(moves[0], laws[moves[0].key][1], None), as_move(moves[1], laws[moves[1].key][0], laws[moves[1].key][1])]
    first.append(as_move(moves[2], broken, None))
    second = [as_move(moves[0], laws[moves[0].key][0], laws[moves[0].key][0])]
    second += [as_move(moves[1], laws[moves[1].key][0], laws[moves[1].key][0]), as_move(moves[2], laws[moves[2].key][1], None)]
    merged, kept = better_of(PalletPlan(first, {}, [], 1.0), PalletPlan(second, {}, [], 2.0))
    assert kept == [moves[0].key, moves[2].key] and merged.planning_s == 3.0
    by_key = {m.transfer.key: m for m in merged.moves}
    assert by_key[moves[0].key].optimum is laws[moves[0].key][0] and by_key[moves[0].key].free is laws[moves[0].key][0]
    assert by_key[moves[1].key].optimum is laws[moves[1].key][0] and by_key[moves[1].key].free is laws[moves[1].key][0]
    assert by_key[moves[2].key].optimum is laws[moves[2].key][1]  # within the limits beats a lower energy that breaks one
    with pytest.raises(ValueError, match="other moves"):
        better_of(PalletPlan(first, {}, [], 1.0), PalletPlan(second[:2], {}, [], 2.0))


def test_an_answer_far_below_its_prediction_is_doubted_and_only_then():
    """``planning.doubt``: an accepted answer more than ``doubt`` below the atlas's
    prediction is served afresh too; one within it, one the rule rejected (served afresh
    anyway where ``fresh``), one without a prediction, or no ``doubt``, is not."""
    from jaxpallet.cell.transfers import _doubted
    from jaxpallet.cell.warm import Decision, Verdict

    served = lambda verdict, excess: Served(None, None, Decision(verdict, excess))
    assert _doubted(served(Verdict.ACCEPTED, -0.0051), 0.005)
    assert not _doubted(served(Verdict.ACCEPTED, -0.0049), 0.005) and not _doubted(served(Verdict.ACCEPTED, -0.5), None)
    assert not _doubted(served(Verdict.ACCEPTED, None), 0.005) and not _doubted(served(Verdict.BREAKS_LIMIT, -0.5), 0.005)


def test_the_first_answer_is_the_fast_planning_and_the_improvement_the_pallet_s():
    """experiment=pallet's first answer plans with experiment=pallet_fast's settings (the
    same fingerprint: one reads the other's moves back), never the full search; its
    improvement with experiment=pallet's own (the fingerprint of ``planning.first=null``)."""
    from jaxpallet.cell.transfers import planning_fingerprint
    from jaxpallet.cli import compose_config

    planning = lambda *o: from_config(PlanningSpec, compose_config(list(o)).planning, "planning")
    main, fast = planning("experiment=pallet"), planning("experiment=pallet_fast")
    alone = planning("experiment=pallet", "planning.first=null")
    assert main.first is not None and main.background and fast.first is None and alone.first is None
    assert not main.first_pass.improve and main.first_pass.refined == 1 and main.first_pass.fresh
    assert planning_fingerprint(main.first_pass) == planning_fingerprint(fast)
    assert planning_fingerprint(main.improvement) == planning_fingerprint(alone) != planning_fingerprint(fast)
    with pytest.raises(jp.ConfigError, match=r"planning\.first\.refined = 9"):
        planning("experiment=pallet", "planning.first.refined=9")


def test_a_case_too_tall_for_the_approach_to_clear_its_neighbours_is_one_line(robot):
    """At the approach point a carried case hangs approach - height above the cases beside
    its place: under the margin no transfer can clear them, and the pattern says so."""
    cell = from_config(jp.CellSpec, {}, "cell")
    with pytest.raises(jp.ConfigError, match=r"pallet\.cycle\.approach = 0\.3 m .* pallet\.case\[2\] = 0\.3 m .* cell\.margin = 0\.05 m"):
        jp.transfers(robot, pallet(case=[0.4, 0.25, 0.3], layers=1), cell)
    assert len(jp.transfers(robot, pallet(case=[0.4, 0.25, 0.2], layers=1), cell)[0]) == 16


@pytest.mark.slow  # a whole job or a compile-heavy run of its own: make test-slow
def test_a_batched_portfolio_runs_its_members_as_each_move_alone(robot):
    """A portfolio's members are not batched: a batch of a portfolio search gives each move
    what ``optimize`` gives it alone (not the bare polish of the top-level spec)."""
    member = lambda name, widths: {
        "name": name,
        "strategy": "none",
        "refine": {"sign_widths": widths, "abs_widths": widths, "iterations": 40, "memory": 30},
    }
    search = {"name": "two", "strategy": "none", "portfolio": [member("a", [5.0, 0.25]), member("b", [1.0, 0.25])]}
    plan = jp.run_plan(name="pallet", M=8, samples=300, search=search)
    moves = [m for m in jp.transfers(robot, pallet(layers=1, rows=1, columns=2))[0] if m.leg == "loaded"]
    batched = plan_batch(plan, robot, [m.task for m in moves])
    for m, (record, _) in zip(moves, batched, strict=True):
        alone = jp.optimize(robot, m.task, M=8, search=search, samples=300)
        assert record.total == pytest.approx(alone.total, rel=1e-9) and record.search_info.portfolio_choice in ("a", "b")
