"""The warm-start rule: one function decides whether a warm answer stands, and says why."""

import dataclasses

import pytest

import jaxpallet as jp
from jaxpallet.cell.warm import Verdict, judge


@pytest.fixture(scope="module")
def record(robot, task):
    return jp.optimize(robot, task, law="poly345").record


def test_a_feasible_answer_near_the_prediction_stands(record):
    d = judge(record, predicted=record.total / 1.004, accept=0.005)
    assert d.accepted and d.verdict is Verdict.ACCEPTED and d.excess == pytest.approx(0.004) and d.reason == ""
    assert judge(record, predicted=None, accept=0.0).accepted  # no prediction: the limits alone


def test_an_answer_above_the_prediction_falls_back_and_says_by_how_much(record):
    d = judge(record, predicted=record.total / 1.02, accept=0.005)
    assert not d.accepted and d.verdict is Verdict.ABOVE_PREDICTION
    assert d.reason == "the warm answer is 2.00% above the atlas's prediction"


def test_an_answer_that_breaks_a_limit_falls_back_first(robot, task, record):
    low = robot.with_params({"limits.reducer_peak_torque": [100.0, 100.0, 100.0]})
    broken = jp.optimize(low, task, law="poly345").record
    d = judge(broken, predicted=broken.total * 2.0, accept=0.005)  # far below the prediction, but infeasible
    assert d.verdict is Verdict.BREAKS_LIMIT and d.reason.startswith("the warm answer breaks reducer_torque of the")
    assert dataclasses.replace(d, verdict=Verdict.ACCEPTED).accepted
