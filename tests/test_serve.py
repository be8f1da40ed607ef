"""Serving a move from warm starts (jaxpallet.cell.serve), the one path of the online planner
and a pallet's transfers: a candidate outside the limits leads to the next, the fallback is
a polynomial path within them, a budget is honoured, calls served side by side in threads
give the answers each gives alone; a pallet's return legs start from the return atlas."""

from __future__ import annotations

import dataclasses
from concurrent.futures import ThreadPoolExecutor

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.cell.atlas import PACKAGED, PACKAGED_RETURN, load_atlas
from jaxpallet.cell.serve import LAWS, Call, answer_of, serve_calls, serve_program, serve_side_by_side
from jaxpallet.cell.transfers import FRESH, Hint, PlanningSpec, WarmMoves, atlas_starts, planning_atlases, transfer_fingerprints
from jaxpallet.plan.answer import Candidate
from jaxpallet.plan.execute import problem_of
from jaxpallet.records import Fallback, Verdict
from jaxpallet.search.problem import resampled
from jaxpallet.search.programs import compiled
from jaxpallet.search.refine import RefineSpec, engine_settings, schedule
from jaxpallet.search.starts import polynomial_starts
from jaxpallet.spec import from_config

SHORT = RefineSpec(sign_widths=(0.1, 0.01), abs_widths=(0.1, 0.01), iterations=30, memory=20)


def pallet(**settings) -> jp.PalletSpec:
    return from_config(jp.PalletSpec, settings, "pallet")


@pytest.fixture(scope="module")
def moves(robot):
    return jp.transfers(robot, pallet(layers=1, rows=1, columns=2))[0]


def _call(robot, move, starts, sources, predicted=None) -> Call:
    plan = jp.run_plan(name=move.key, M=8, search={"name": "serve", "strategy": "none", "refine": dataclasses.asdict(SHORT)})
    report = problem_of(plan, robot, move.task)
    laws = list(np.asarray(polynomial_starts(report, None, LAWS)))
    return Call(move.task, plan, resampled(report, 150), report, np.stack([*starts, *laws]), (*sources, *LAWS), predicted)


def test_a_candidate_outside_the_limits_leads_to_the_next_and_the_fallback_is_a_polynomial_within_them(robot, moves):
    move = moves[0]
    atlas = load_atlas("default")
    good = atlas.candidates(move.task, 1)[0][0].z
    wild = 40.0 * np.ones_like(good)  # far outside the speed and torque limits
    call = _call(robot, move, [good], ["atlas"])
    answer = answer_of(call, [Candidate(wild, "wild"), Candidate(good, "atlas")], tighten=False)
    assert answer.source == "atlas" and answer.feasible and answer.fallback is Fallback.NONE and answer.measured == 2
    alone = answer_of(call, [Candidate(wild, "wild")], tighten=False)
    assert alone.feasible and alone.fallback is Fallback.POLYNOMIAL and alone.source in LAWS


def test_a_call_refined_side_by_side_equals_its_one_program(robot, moves):
    # the online planner's way (the candidates' refinements on threads, one each) and the
    # pallet's (one program refining them in turn): the same scores, choice and refinements
    atlas = load_atlas("default")
    offered, predicted = atlas.candidates(moves[1].task, 3)
    call = _call(robot, moves[1], [c.z for c in offered], [c.source for c in offered], predicted)
    sched, starts = schedule(SHORT), jnp.asarray(call.starts)
    program = compiled(serve_program, (*engine_settings(SHORT), 2), call.coarse, starts, sched)
    one = jax.device_get(program(call.coarse, starts, sched))
    with ThreadPoolExecutor(2) as pool:
        split = serve_side_by_side(call.coarse, call.starts, sched, SHORT, 2, pool)
    np.testing.assert_array_equal(split[0], one[0])
    np.testing.assert_array_equal(split[2], one[2])
    assert split[1].best.shape == one[1].best.shape == (2, call.starts.shape[1])
    np.testing.assert_allclose(split[1].best, one[1].best, rtol=1e-7, atol=1e-9)  # (bit for bit at XLA's default optimisation)
    np.testing.assert_allclose(split[1].best_energy, one[1].best_energy, rtol=1e-10)
    np.testing.assert_array_equal(split[1].evaluations, one[1].evaluations)


@pytest.mark.slow  # a whole job or a compile-heavy run of its own: make test-slow
def test_calls_served_in_threads_equal_each_served_alone_and_honour_the_budget(robot, moves):
    calls, atlases = [], planning_atlases(PlanningSpec(atlas="default", return_atlas="default"))
    for m in moves:
        starts, sources, predicted, _ = atlas_starts(robot, m, atlases, None, 2)
        calls.append(_call(robot, m, starts[:2], sources[:2], predicted))
    together = serve_calls(robot, calls, SHORT, 2, 0.003, "test", threads=2)
    alone = [serve_calls(robot, [c], SHORT, 2, 0.003, "test", threads=1)[0] for c in calls]
    # one program of both calls, one of each: the same to rounding (bit for bit at XLA's
    # default optimisation; at make test's -O0 the answers 2e-9 apart, their energies 2e-10)
    for a, b in zip(together, alone, strict=True):
        np.testing.assert_allclose(a.answer.z, b.answer.z, rtol=1e-7, atol=1e-9)
        assert a.record.total == pytest.approx(b.record.total, rel=1e-8)
        assert a.record.search_info.served in (Verdict.ACCEPTED, Verdict.ABOVE_PREDICTION)
    budget = dataclasses.replace(SHORT, evaluations=8)
    cut = serve_calls(robot, calls[:1], budget, 1, 0.003, "test", threads=1)[0]
    # the refinement stops at its budget (the candidates' scores and the exact checks besides)
    assert cut.record.search_info.evaluations <= len(calls[0].starts) + 8 + 2


def test_a_return_leg_starts_from_the_return_atlas_with_a_prediction(robot, moves):
    loaded, back = moves[0], moves[1]
    both = planning_atlases(PlanningSpec(atlas="default", return_atlas="default"))
    starts, sources, predicted, inside = atlas_starts(robot, back, both, None, 4)
    assert inside and predicted is not None and sources[0] == "atlas" and len(starts) == 4
    # without a return atlas the return leg runs the atlas's answers backwards, with no prediction
    only = planning_atlases(PlanningSpec(atlas="default"))
    family = problem_of(jp.run_plan(name="x", M=8), robot, back.task).family
    starts, sources, predicted, inside = atlas_starts(robot, back, only, family, 4)
    assert inside and predicted is None and all("run backwards" in s for s in sources)
    assert atlas_starts(robot, loaded, both, None, 3)[2] is not None  # the loaded leg: the atlas's own prediction


def test_a_transfer_replans_when_the_return_atlas_or_the_serving_changes(robot, moves, tmp_path):
    plan = jp.run_plan(name="pallet", M=8, samples=300)
    back = tmp_path / "return.npz"
    back.write_bytes(PACKAGED_RETURN.read_bytes())
    base = PlanningSpec(atlas=str(PACKAGED), return_atlas=str(back))
    fps = lambda planning: transfer_fingerprints(plan, robot, moves, planning)
    same = fps(base)
    assert fps(dataclasses.replace(base, return_atlas="default")) == same  # the same bytes, another path
    for planning in (
        dataclasses.replace(base, return_atlas=None),
        dataclasses.replace(base, improve=False),
        dataclasses.replace(base, refined=1),
        dataclasses.replace(base, rounds=0),
        dataclasses.replace(base, coarse=300),
        dataclasses.replace(base, candidates=8),
        dataclasses.replace(base, fresh=True),
        dataclasses.replace(base, free_refine=RefineSpec(iterations=150)).free,  # the moves without the cell: their own refinement
    ):
        assert all(fps(planning)[k] != same[k] for k in same), planning
    assert fps(base.free) == same  # (without a refinement of their own: the warm one)
    fresh = dataclasses.replace(base, fresh=True)
    for planning in (dataclasses.replace(fresh, fresh_samples=200), dataclasses.replace(fresh, fresh_refined=2)):
        assert all(fps(planning)[k] != fps(fresh)[k] for k in same), planning
    back.write_bytes(PACKAGED_RETURN.read_bytes() + b"\0")
    assert all(fps(base)[k] != same[k] for k in same)


def test_more_refined_than_candidates_is_one_line():
    with pytest.raises(jp.ConfigError, match=r"planning\.refined"):
        from_config(PlanningSpec, {"candidates": 3, "refined": 4}, "planning")


def test_a_fresh_call_starts_from_the_polynomial_paths_on_its_grid_held_to_the_warm_prediction(robot, moves):
    """What the warm starts did not serve is served again from the 3-4-5 and 4-5-6-7 paths
    alone, on ``fresh_samples`` cells, and judged against the same prediction as its warm
    call (the same move without the cell where there is one; else the atlas's)."""
    plan = jp.run_plan(name="pallet", M=8, search="best")
    planning = PlanningSpec(atlas="default", return_atlas="default", fresh_samples=240)
    warm = WarmMoves(robot, plan, planning_atlases(planning), planning)
    move = moves[0]
    call = warm.fresh_call(move)
    assert call.sources == LAWS and call.coarse.grid.size == 240 and call.plan.search.refine == FRESH
    np.testing.assert_array_equal(call.starts, np.asarray(polynomial_starts(call.report, None, LAWS)))
    assert call.predicted == pytest.approx(warm.call(move, []).predicted, rel=1e-12) and call.predicted is not None
    hint = Hint(np.asarray(call.starts[0]), 1234.5, "the move without the cell")
    held = warm.fresh_call(move, hint)
    assert held.predicted == 1234.5 == warm.call(move, [], hint).predicted and held.inside
