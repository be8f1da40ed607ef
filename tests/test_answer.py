"""One checked answer (jaxpallet.plan.answer): the ordering, a rejected candidate, a
tightening, a fallback, and a run that enforced nothing."""

import dataclasses

import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.plan.answer import TIGHTENINGS, Candidate, checked, checked_answer, checked_each, feasibility_first

JERK = jp.LimitsSpec(speed=False, torque=False, rms=False, jerk_vs_345=2.0)
QUICK = jp.RefineSpec(sign_widths=(1.0, 0.1), abs_widths=(1.0, 0.1), iterations=60, memory=20)


@pytest.fixture(scope="module")
def setting(robot, task):
    """M = 8 under a jerk bound of 2 x the 3-4-5 law's: the problem on its report grid, the
    polynomial start (within the bound), a vector far outside it, and the plan."""
    problem = jp.make_problem(robot, task, 8, limits=JERK)
    start = np.asarray(jp.polynomial_start(robot, task, problem))
    search = jp.SearchSpec(name="quick", strategy="none", refine=QUICK)
    plan = jp.run_plan(name="answer", M=8, samples=1000, search=search, limits=JERK)
    return problem, start, start + 0.3, plan


def test_feasibility_first_orders_within_the_limits_by_energy_then_outside_by_excess():
    keys = {
        "within, low": feasibility_first(True, 850.0, 0.9),
        "within, high": feasibility_first(True, 900.0, 0.5),
        "outside, slightly": feasibility_first(False, 700.0, 1.01),
        "outside, far": feasibility_first(False, 600.0, 3.0),
    }
    assert sorted(keys, key=keys.get) == ["within, low", "within, high", "outside, slightly", "outside, far"]


def test_a_rejected_candidate_leads_to_the_next(setting):
    problem, start, wild, plan = setting
    assert not checked(plan, problem, wild).feasibility.feasible and checked(plan, problem, start).feasibility.feasible
    answer = checked_answer(plan, problem, [Candidate(wild, "wild"), Candidate(start, "poly345")], refine=False)
    assert (answer.source, answer.measured, answer.fallback, answer.tightenings) == ("poly345", 2, jp.Fallback.NONE, 0)
    np.testing.assert_array_equal(answer.z, start)
    # best first: a candidate within the limits ends the checks (the next is never measured)
    first = checked_answer(plan, problem, [Candidate(start, "poly345"), Candidate(wild, "wild")], refine=False)
    assert (first.source, first.measured) == ("poly345", 1)


def test_an_answer_outside_the_limits_falls_back_or_is_flagged(setting):
    problem, start, wild, plan = setting
    back = checked_answer(plan, problem, [Candidate(wild, "wild")], fallbacks=[Candidate(start, "start")], refine=False)
    assert (back.source, back.fallback, back.feasible) == ("start", jp.Fallback.START, True)
    poly = checked_answer(
        plan,
        problem,
        [Candidate(wild, "wild")],
        fallbacks=[Candidate(wild, "x"), Candidate(start, "poly345")],
        fallback=jp.Fallback.POLYNOMIAL,
        refine=False,
    )
    assert (poly.source, poly.fallback) == ("poly345", jp.Fallback.POLYNOMIAL)  # the first fallback within the limits
    flagged = checked_answer(plan, problem, [Candidate(wild, "wild"), Candidate(wild + 0.3, "wilder")], refine=False)
    assert (flagged.fallback, flagged.feasible, flagged.measured) == (jp.Fallback.INFEASIBLE, False, 2)
    assert flagged.source == "wild"  # outside the limits, the smaller excess
    assert flagged.checked.key < checked(plan, problem, wild + 0.3).key


def test_a_tightening_refines_an_answer_outside_the_limits_into_them(setting):
    problem, start, _, plan = setting
    near = start + 0.02 * np.random.default_rng(0).standard_normal(start.shape)  # jerk 1.35 x its bound
    assert checked(plan, problem, near).feasibility.worst.ratio == pytest.approx(1.348, abs=1e-3)
    answer = checked_answer(plan, problem, [Candidate(near, "near")], fallbacks=[Candidate(start, "start")])
    assert 1 <= answer.tightenings <= TIGHTENINGS and answer.evaluations > 0 and answer.time.run_s > 0.0
    assert answer.feasible and answer.fallback is jp.Fallback.NONE and answer.source == "near"  # refined from it, not the start
    assert answer.checked.total < 0.9 * checked(plan, problem, start).total  # well below the fallback it did not need


def test_a_run_that_enforced_nothing_reports_its_answer(robot, task, setting):
    _, start, wild, _ = setting
    free = jp.make_problem(robot, task, 8, limits=jp.limits_spec("none"))
    plan = jp.run_plan(name="free", M=8, samples=1000, search="gradient", limits="none")
    answer = checked_answer(plan, free, [Candidate(wild, "wild")], fallbacks=[Candidate(start, "start")])
    assert (answer.source, answer.fallback, answer.tightenings) == ("wild", jp.Fallback.NONE, 0)


def test_a_run_that_enforced_nothing_reports_the_lowest_energy_whatever_the_ratings(monkeypatch, robot, task, setting):
    """With no limit enforced every candidate is measured and the lowest energy is the answer,
    even where it breaks a rating that a higher candidate keeps (as ``optimize`` with limits
    off reports its search's answer); under limits the one within them comes first."""
    from jaxpallet.plan import answer as module

    _, start, _, _ = setting
    free = jp.make_problem(robot, task, 8, limits=jp.limits_spec("none"))
    plan = jp.run_plan(name="free", M=8, samples=1000, search="gradient", limits="none")
    low = np.asarray(jp.run_refine(QUICK, free, start)[0].best)
    real = module.checked

    def over_a_rating(plan, problem, z):  # the lower motion made to break a rating (no ratio is within 1 - 1)
        c = real(plan, problem, z)
        return dataclasses.replace(c, feasibility=dataclasses.replace(c.feasibility, tolerance=-1.0)) if np.array_equal(z, low) else c

    monkeypatch.setattr(module, "checked", over_a_rating)
    candidates = [Candidate(start, "start"), Candidate(low, "refined")]
    answer = checked_answer(plan, free, candidates)
    assert (answer.source, answer.measured, answer.feasible) == ("refined", 2, False)
    assert answer.checked.total < real(plan, free, start).total
    limited = jp.make_problem(robot, task, 8, limits=JERK)
    answer = checked_answer(jp.run_plan(name="jerk", M=8, samples=1000, limits=JERK), limited, candidates, refine=False)
    assert (answer.source, answer.measured, answer.feasible) == ("start", 1, True)


def test_checked_each_tightens_a_lower_answer_that_a_feasible_candidate_would_hide(setting):
    """checked_answer stops at the first candidate within the limits (the start, after the
    answer just outside them); checked_each decides each as a run of its own, so the
    answer is tightened into the limits and, lower than the start, reported."""
    problem, start, _, plan = setting
    near = start + 0.02 * np.random.default_rng(0).standard_normal(start.shape)  # jerk 1.35 x its bound
    candidates = [Candidate(near, "near"), Candidate(start, "start")]
    hidden = checked_answer(plan, problem, candidates)
    assert (hidden.source, hidden.tightenings, hidden.measured) == ("start", 0, 2)
    each = checked_each(plan, problem, candidates)
    assert (each.source, each.feasible, each.fallback) == ("near", True, jp.Fallback.NONE)
    assert 1 <= each.tightenings <= TIGHTENINGS and each.measured >= 2 and each.checked.total < 0.9 * hidden.checked.total
    assert checked_each(plan, problem, candidates[::-1]).source == "near"  # the order does not hide it either
