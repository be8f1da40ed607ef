"""Gradient refinement with continuation, and the search methods that use it."""

import dataclasses
import types

import jax.numpy as jnp
import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.spec import settings

QUICK = jp.RefineSpec(sign_widths=(5.0, 0.25), abs_widths=(5.0, 0.25), iterations=120, memory=30)
"""A short two-stage schedule (limits off: one plain minimisation per stage)."""


@pytest.fixture(scope="module")
def refined(problem8, start):
    return jp.run_refine(QUICK, problem8, start)


def test_refinement_lowers_the_energy_and_reports_the_exact_one(problem8, start, refined, count_compiles):
    e0 = float(jp.total_energy(problem8, start))  # the 3-4-5 path, 1095 J
    result, _ = refined
    assert float(result.stage_energy[0]) == pytest.approx(e0, rel=1e-12)
    assert float(result.best_energy) < 0.85 * e0  # more than 15% saved
    exact = float(jp.total_energy(problem8, jnp.asarray(result.best)))  # no smoothing
    assert float(result.best_energy) == pytest.approx(exact, rel=1e-12)
    smoothed = float(jp.total_energy(problem8, jnp.asarray(result.best), jp.Smoothing(jnp.asarray(20.0), jnp.asarray(20.0))))
    assert abs(smoothed - exact) > 1e-3  # the smoothing is real, and it is not what is reported
    assert int(result.evaluations) > QUICK.stages
    assert float(result.mismatch) == 0.0  # every line-search trial evaluated where optax's step asked
    with count_compiles() as counter:  # the one program cache: no second compile
        again, _ = jp.run_refine(QUICK, problem8, start)
    assert counter.count == 0
    np.testing.assert_array_equal(again.best, result.best)


def test_one_program_serves_every_schedule(problem8, start, refined, count_compiles):
    """A schedule's numbers are arguments: other widths, steps, rounds or tolerances (and
    up to 16 stages) run in the program already compiled."""
    other = dataclasses.replace(QUICK, sign_widths=(9.0, 3.0, 1.0), abs_widths=(7.0, 2.0, 0.5), iterations=40, tolerance=1e-9)
    with count_compiles() as counter:
        result, _ = jp.run_refine(other, problem8, start)
    assert counter.count == 0
    assert len(result.stage_energy) == other.stages + 1 and np.all(np.isfinite(result.stage_energy))
    assert float(result.best_energy) < float(result.stage_energy[0])


def test_an_evaluation_budget_stops_the_refinement_with_an_exact_check(problem8, start, refined, count_compiles):
    """A budget (the online planner's deadline) ends the refinement where it is spent: the
    current iterate checked exactly, no more evaluations than the budget, in the program
    already compiled; the answer is still no worse than the start and no better than the
    unbudgeted run's."""
    budgeted = dataclasses.replace(QUICK, evaluations=25)
    with count_compiles() as counter:
        result, _ = jp.run_refine(budgeted, problem8, start)
    assert counter.count == 0
    assert int(result.evaluations) == 25
    assert int(refined[0].evaluations) > 100  # the unbudgeted run goes on well past it
    e0, e = float(result.stage_energy[0]), float(result.best_energy)
    assert float(refined[0].best_energy) < e < e0
    assert e == pytest.approx(float(jp.total_energy(problem8, jnp.asarray(result.best))), rel=1e-12)  # exact, no smoothing


def test_refinement_never_reports_worse_than_its_start(problem8, refined):
    # From a refined answer, one tiny stage with a huge smoothing width: the smoothed
    # optimum is poor, so the exact energy after it is worse than the start, and the start
    # is what comes back.
    z0 = np.asarray(refined[0].best)
    e0 = float(jp.total_energy(problem8, jnp.asarray(z0)))
    spec = jp.RefineSpec(sign_widths=(500.0,), abs_widths=(2000.0,), iterations=30)
    result, _ = jp.run_refine(spec, problem8, z0)
    assert float(result.stage_energy[1]) > e0
    assert float(result.best_energy) == pytest.approx(e0, rel=1e-12)
    np.testing.assert_array_equal(result.best, z0)


def test_gradient_preset_runs_its_continuation(problem8, start):
    grad = dataclasses.replace(jp.load_search("gradient"), refine=QUICK)
    found = jp.run_method(grad, problem8, start, seed=0)
    e0 = float(jp.total_energy(problem8, start))
    assert float(jp.total_energy(problem8, jnp.asarray(found.z))) < 0.85 * e0
    info = found.info
    assert info.refine_stage_energy[0] == pytest.approx(e0, rel=1e-12) and len(info.refine_stage_energy) == 3
    assert info.stop is jp.StopReason.REFINED and info.strategy == "optax lbfgs" and info.evaluations > 100


def test_hybrid_preset_runs_cma_es_then_the_refinement(problem8, start):
    """The hybrid preset's two stages both run: CMA-ES improves on the start, and the
    refinement then improves on CMA-ES's best."""
    hybrid = dataclasses.replace(jp.load_search("hybrid"), max_generations=40, population_size=16, progress_every=0, refine=QUICK)
    found = jp.run_method(hybrid, problem8, start, seed=0)
    info = found.info
    assert info.strategy == "CMA_ES + optax lbfgs"
    assert info.generations == 40 and info.stop is jp.StopReason.MAX_GENERATIONS  # the evolutionary stage's stop
    assert info.evaluations > 16 * 40  # CMA-ES's evaluations and the refinement's
    cma_best = info.history[-1]
    assert cma_best < info.history[0]  # CMA-ES lowered the energy ...
    # ... the refinement started there (the history is the float32 ranking's, within 2e-6 of float64) ...
    assert info.refine_stage_energy[0] == pytest.approx(cma_best, rel=2e-6)
    assert float(jp.total_energy(problem8, jnp.asarray(found.z))) < cma_best - 10.0  # ... and lowered it further


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"optimizer": "sgd"}, r"search\.refine\.optimizer = 'sgd' must be lbfgs or adam"),
        ({"sign_widths": [1.0, 0.0], "abs_widths": [1.0, 0.1]}, r"search\.refine\.sign_widths = \[1\.0, 0\.0\] must all be finite and > 0"),
        ({"abs_widths": [1.0]}, r"search\.refine\.abs_widths = \(1\.0,\) needs one width per stage"),
        ({"iterations": 0}, r"search\.refine\.iterations = 0 must be a whole number >= 1"),
    ],
)
def test_bad_refine_settings(change, message):
    gradient = jp.load_search("gradient")
    refine = {**dataclasses.asdict(gradient.refine), **change}
    with pytest.raises(jp.ConfigError, match=message):
        jp.search_spec({**dataclasses.asdict(gradient), "refine": refine})


def test_gradient_only_needs_a_refinement():
    with pytest.raises(jp.ConfigError, match=r"search\.refine \(or search\.portfolio\) must say how to search"):
        jp.search_spec({"name": "x", "strategy": "none"})


@pytest.mark.slow  # a whole job or a compile-heavy run of its own: make test-slow
def test_a_line_search_mismatch_fails_loudly(problem8, start, refined, monkeypatch):
    """The engine evaluates each trial step where optax's zoom line search will take it
    (its private rule, copied); if that ever differs (another optax), the run raises
    instead of minimising with wrong values. Here the engine is made to evaluate half the
    step optax takes."""
    from jaxpallet.search import programs, refine
    from jaxpallet.search.method import refine_info

    result, _ = refined
    assert refine_info(result, False).line_search_mismatch == 0.0  # the real engine: every trial where optax asked
    true_step = refine._next_stepsize
    monkeypatch.setattr(refine, "_next_stepsize", lambda ls: 0.5 * true_step(ls))
    monkeypatch.setattr(programs, "_PROGRAMS", {})  # compile the changed engine, not the cached one
    wrong, _ = jp.run_refine(QUICK, problem8, start)
    assert float(wrong.mismatch) > 0.0
    with pytest.raises(refine.LineSearchError, match=r"optax \d"):
        refine_info(wrong, False)
    with pytest.raises(refine.LineSearchError):
        jp.run_method(dataclasses.replace(jp.load_search("gradient"), refine=QUICK), problem8, start, 0)


def test_optax_is_a_version_the_engine_supports():
    """pyproject.toml pins optax to the versions whose private line-search state the engine
    reads (jaxpallet/search/refine.py); the installed one is among them."""
    import importlib.metadata
    from pathlib import Path

    import tomllib
    from packaging.requirements import Requirement

    deps = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())["project"]["dependencies"]
    (optax,) = [Requirement(d) for d in deps if Requirement(d).name == "optax"]
    assert optax.specifier and optax.specifier.contains(importlib.metadata.version("optax"))
    assert not optax.specifier.contains("0.3.0")  # a pin: no release past the tested ones


def test_one_trajectory_computes_with_the_fft_at_high_orders_and_the_same_values(monkeypatch):
    """A refinement of one vector computes above M = 64 with the FFT synthesis (faster
    there than the matrix product's basis, read twice an evaluation for one vector), to
    the same energy; at M = 64 and below, and for a population, with the problem's own."""
    import jax

    from jaxpallet.search import refine as module
    from jaxpallet.search.problem import for_one

    robot, task = jp.load_robot(), jp.load_task("paper")
    low = jp.make_problem(robot, task, 64, samples=300, limits=jp.limits_spec("default"))
    assert for_one(low) is low
    high = jp.make_problem(robot, task, 65, samples=300, limits=jp.limits_spec("default"))
    one = for_one(high)
    assert (high.synthesis, one.synthesis) == ("matmul", "fft") and one.basis.table.size == 0
    z = 1e-3 * jax.random.normal(jax.random.key(3), (high.dim,), dtype=jnp.float64)
    assert float(jp.total_energy(one, z)) == pytest.approx(float(jp.total_energy(high, z)), rel=1e-12)

    class Ran(Exception):
        pass

    def run_program(build, settings, problem, *args):
        raise Ran(problem.synthesis)

    monkeypatch.setattr(module, "run_program", run_program)
    with pytest.raises(Ran, match=r"^fft$"):
        jp.run_refine(QUICK, high, z)


def test_the_lbfgs_direction_is_optaxs_with_its_memory_kept_apart():
    """The engine's L-BFGS keeps its memory (past steps and gradient changes) outside the
    loop's branches and skips unused rows instead of zeroing them; its direction must be
    optax's ``scale_by_lbfgs`` update bit for bit, through the ring buffer's wrap, a pair of
    zero curvature, and a fresh minimisation that leaves the old rows in place (one of them
    not finite: optax zeroes it, the engine must skip it); in a program of more rows than
    the schedule's memory (``memory_capacity``) too. Each side's step is compiled, as in a
    refinement (and about ten times faster to test than op by op)."""
    import jax
    import optax

    from jaxpallet.search.refine import STEPPERS

    memory, dim = 3, 7
    rng = np.random.default_rng(5)
    reference = optax.scale_by_lbfgs(memory_size=memory)
    sched = types.SimpleNamespace(memory=jnp.asarray(memory, jnp.int32))  # (what settle reads of a Schedule)
    points = [jnp.asarray(rng.standard_normal(dim)) for _ in range(9)]
    grads = [jnp.asarray(rng.standard_normal(dim)) for _ in range(9)]
    grads[4] = grads[3] + jnp.zeros(dim).at[0].set(1.0) * 0.0  # no gradient change: optax's weight 0
    poisoned = [*grads[:5], jnp.full(dim, jnp.nan), *grads[6:]]  # a non-finite gradient (into row 1), then a fresh start
    theirs_update = jax.jit(reference.update)
    for rows in (memory, memory + 4):
        stepper = STEPPERS["lbfgs"](rows)
        begin, settle = stepper.begin, stepper.settle
        step = jax.jit(lambda ours, kept, x, g, begin=begin, settle=settle: settle(begin(ours, x, jnp.asarray(1.0), g, None), kept, sched))
        for sequence, fresh_at in ((grads, None), (grads, 5), (poisoned, 6)):
            ours, kept, theirs = stepper.init(points[0]), stepper.memory(points[0]), reference.init(points[0])
            for i, (x, g) in enumerate(zip(points, sequence, strict=True)):
                if i == fresh_at:  # a new minimisation: optax's state afresh, ours keeps the stale rows
                    ours, theirs = stepper.init(x), reference.init(x)
                ours, kept = step(ours, kept, x, g)
                direction, theirs = theirs_update(g, theirs, x)
                np.testing.assert_array_equal(np.asarray(ours.direction), -np.asarray(direction))
            assert int(ours.count) == int(theirs.count)
            assert np.all(np.isfinite(np.asarray(ours.direction)))  # (after the poisoned row: skipped, not read)
        assert jax.tree_util.tree_leaves(kept)[0].shape == (rows, dim)
        assert not np.any(np.asarray(kept[0][memory:]))  # the rows beyond the memory are never written


def test_refinements_of_several_memories_share_one_program(problem8, start, refined, count_compiles):
    """``memory_capacity``: a refinement of memory m in a program of more rows gives the
    program of m rows' answer bit for bit, and refinements of other memories run in that
    program without a compile; the capacity is not part of a result's fingerprint (it
    cannot change one), and it may not be below the memory."""
    roomy = dataclasses.replace(QUICK, memory_capacity=200)
    result, _ = jp.run_refine(roomy, problem8, start)
    np.testing.assert_array_equal(result.best, refined[0].best)
    assert int(result.evaluations) == int(refined[0].evaluations)
    with count_compiles() as counter:
        other, _ = jp.run_refine(dataclasses.replace(roomy, memory=200), problem8, start)
    assert counter.count == 0
    assert float(other.best_energy) != float(result.best_energy)  # (another memory: another run, same program)
    assert settings(roomy) == settings(QUICK)
    with pytest.raises(jp.ConfigError, match=r"search\.refine\.memory_capacity = 20 must be 0 or at least memory \(30\)"):
        jp.search_spec({"name": "x", "strategy": "none", "refine": {**dataclasses.asdict(QUICK), "memory_capacity": 20}})
