"""The cell's geometry: box distances against hand-worked cases, the joints' ranges and the
clearance as limits, a transfer pushed clear of a case, and one-line errors at the ends."""

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.model.geometry import clearances, nearest_clearance, separations


def _row(centre, size, yaw=0.0):
    return jnp.asarray(jp.Box(tuple(centre), tuple(size), yaw).row)


UNIT = _row((0, 0, 0), (1, 1, 1))


@pytest.mark.parametrize(
    ("other", "distance", "separation"),
    [
        (_row((2, 0, 0), (1, 1, 1)), 1.0, 1.0),  # apart along x: face to face
        (_row((1, 0, 0), (1, 1, 1)), 0.0, 0.0),  # touching
        (_row((0.8, 0, 0), (1, 1, 1)), -0.2, -0.2),  # overlapping by 0.2
        (_row((0, 0, 1.3), (1, 1, 1)), 0.3, 0.3),  # above, 0.3 apart
        (_row((2, 2, 0), (1, 1, 1)), math.sqrt(2), 1.0),  # corner to corner: the separation is a lower bound
        (_row((2, 0, 2), (1, 1, 1)), math.sqrt(2), 1.0),  # edge to edge, above and aside
        (_row((2, 0, 0), (1, 1, 1), math.pi / 4), 1.5 - math.sqrt(0.5), 1.5 - math.sqrt(0.5)),  # turned 45°: its corner first
    ],
)
def test_signed_distance_of_two_boxes(other, distance, separation):
    assert float(jp.box_distance(UNIT, other)) == pytest.approx(distance, abs=1e-12)
    assert float(jp.box_separation(UNIT, other)) == pytest.approx(separation, abs=1e-12)
    assert float(jp.box_distance(other, UNIT)) == pytest.approx(distance, abs=1e-12)  # symmetric


def test_the_separation_never_exceeds_the_distance_and_is_vectorised_exactly():
    rng = np.random.default_rng(0)
    one_separation, one_distance = jax.jit(jp.box_separation), jax.jit(jp.box_distance)  # the scalar functions, one pair at a time
    for _ in range(50):
        a = jnp.asarray(np.concatenate([rng.normal(size=3), rng.uniform(0.05, 0.6, 3), rng.uniform(-3, 3, 1)]))
        many = jnp.asarray(np.concatenate([rng.normal(size=(6, 3)), rng.uniform(0.05, 0.6, (6, 3)), rng.uniform(-3, 3, (6, 1))], axis=1))
        sep = np.asarray(separations(many, a))
        np.testing.assert_allclose(sep, [float(one_separation(a, b)) for b in many], atol=1e-12)
        dist = np.array([float(one_distance(a, b)) for b in many])
        assert np.all(sep <= dist + 1e-12)
        np.testing.assert_allclose(sep[dist < 0], dist[dist < 0], atol=1e-12)  # overlapping: both are the depth


@pytest.mark.parametrize("floor", [0.0, None])
@pytest.mark.parametrize("count", [0, 3])
def test_the_nearest_clearance_is_the_least_with_its_gradient(floor, count):
    """A search's clearance: the least of every obstacle's and the floor's (padding
    included), the gradient that of the least (unique at a random pose) alone."""
    rng = np.random.default_rng(count)
    boxes = [jp.Box(tuple(rng.uniform(-1, 1, 3)), tuple(rng.uniform(0.2, 0.8, 3)), float(rng.uniform(-3, 3))) for _ in range(count)]
    cell = jp.Cell(obstacles=tuple(boxes), carried=(0.4, 0.3, 0.2), floor=floor).arrays()
    least = jax.jit(jax.value_and_grad(lambda p: jnp.min(clearances(cell, (p[0], p[1], p[2]), p[3]))))
    nearest = jax.jit(jax.value_and_grad(lambda p: nearest_clearance(cell, (p[0], p[1], p[2]), p[3])))
    for p in rng.uniform([-2, -2, 0, -3], [2, 2, 2, 3], (40, 4)):
        (value, grad), (want, want_grad) = nearest(jnp.asarray(p)), least(jnp.asarray(p))
        assert float(value) == float(want)
        np.testing.assert_allclose(grad, want_grad, rtol=1e-12, atol=1e-15)


def test_a_pose_outside_the_joint_ranges_is_one_line(robot):
    far_left = jp.task_from_config({"start": [1.2, 1.8, 0.8, 0.0], "end": [-1.2, 1.2, 0.5, 9.0], "duration": 3.5})  # θ4 = 9 - θ1 > 2π
    with pytest.raises(jp.UnreachablePoseError, match=r"the end pose .* needs θ4 = .* outside its range \[-360°, 360°\]"):
        jp.joint_boundary(robot, far_left)
    ranges = jp.JointRanges(low=(-3.2, 0.2617993877991494, 1.3, 0.35, -6.3), high=(3.2, 1.0, 4.1, 2.88, 6.3))  # θ2 up to 57°
    with pytest.raises(jp.UnreachablePoseError, match=r"the start pose .* needs θ2 = 58.7°"):
        jp.joint_boundary(robot.replace(ranges=ranges), jp.load_task("paper"))


def test_an_end_inside_an_obstacle_is_one_line(robot, task):
    inside = jp.Box.standing((1.2, 1.8), (0.6, 0.6, 1.0), top=0.9, name="column")  # S0's tool point is 0.1 m under its top
    with pytest.raises(jp.UnreachablePoseError, match=r"the start pose .* puts the carried box .* m inside the column"):
        jp.optimize(robot, task, law="poly345", cell=jp.Cell(obstacles=(inside,)))


QUICK = {
    "name": "quick",
    "strategy": "none",
    "min_samples": 200,
    "refine": {"sign_widths": [5.0, 0.5, 0.05], "abs_widths": [5.0, 0.5, 0.05], "iterations": 240, "memory": 40, "tolerance": 1e-10},
}


@pytest.fixture(scope="module")
def column_moves(robot, task):
    """The paper's move at M = 6 with and without a column in its way: the free optimum
    passes 0.2 m above the column's footprint centre's height, the column rises through it."""
    column = jp.Box.standing((-0.19, 1.94), (0.6, 0.6, 0.7), top=0.70, name="column")
    cell = jp.Cell(obstacles=(column,), carried=(0.3, 0.3, 0.15), margin=0.05)
    free = jp.optimize(robot, task, M=6, search=QUICK, limits="none", samples=400)
    checked = jp.optimize(robot, task, M=6, search=QUICK, limits="none", samples=400, cell=dataclasses.replace(cell, enforce=False))
    clear = jp.optimize(robot, task, M=6, search=QUICK, limits="none", samples=400, cell=cell)
    return free, checked, clear


@pytest.mark.slow  # a whole job or a compile-heavy run of its own: make test-slow
def test_a_transfer_through_a_case_is_pushed_clear_of_it(column_moves):
    free, checked, clear = column_moves
    assert "clearance" not in free.record.limits.limits  # no cell: nothing to clear, nothing reported
    through = checked.record.limits.limits["clearance"]
    assert through.peak[0] < 0.0 and not checked.feasible and through.labels == ("column",)  # the free answer goes through it
    kept = clear.record.limits.limits["clearance"]
    assert clear.feasible and kept.enforced and kept.peak[0] >= 0.05 * (1 - 1e-3)  # now it keeps the margin
    assert clear.total > free.total  # clearance costs energy
    tool = clear.series.tool
    assert np.all(np.isfinite(tool))


@pytest.mark.slow  # a whole job or a compile-heavy run of its own: make test-slow
def test_every_result_reports_the_joints_ranges(column_moves):
    for r in column_moves:
        ranges = r.record.limits.limits["joint_range"]
        assert ranges.labels == ("θ1", "θ2", "θ3", "θ3 − θ2", "θ4") and max(ranges.ratio) < 1.0


def test_a_polynomial_law_through_the_column_is_lifted_by_the_lowest_detour_that_clears(robot, task):
    """The 3-4-5 path of the paper's move runs through the column; its collision-free
    version is the lowest detour height that clears it: the next lower one does not."""
    from jaxpallet.cell.detour import DETOURS, clear_polynomial, clears, law_record

    column = jp.Box.standing((-0.19, 1.94), (0.6, 0.6, 0.7), top=0.70, name="column")
    cell = jp.Cell(obstacles=(column,), carried=(0.3, 0.3, 0.15), margin=0.05)
    plan = jp.run_plan(name="detour", law="poly345", samples=300)
    plain = law_record(plan, robot, task, cell, "poly345")
    assert not clears(plain)
    lifted = clear_polynomial(plan, robot, task, cell, "poly345", plain)
    assert lifted is not None and clears(lifted) and lifted.name.startswith("poly345 +")
    height = float(lifted.name.split("+")[1].split()[0])
    k = int(np.argmin(np.abs(np.asarray(DETOURS) - height)))
    assert k == 0 or not clears(law_record(plan, robot, task, cell, "poly345", DETOURS[k - 1]))
    assert lifted.total > plain.total  # the detour costs energy


def test_both_polynomial_laws_with_or_without_a_detour_are_measured_by_one_program(robot, task):
    """The law is an argument of the measures' program, not part of its shape: once the
    3-4-5 law is measured (and lifted), the 4-5-6-7 law compiles nothing, with or without
    a detour, neither compiles nor loads a measures program of its own, and its motion is
    the named law's (to rounding)."""
    from jaxpallet._compiles import compile_log
    from jaxpallet.cell.detour import law_record
    from jaxpallet.motion.polynomial import PROFILES, law_index, polynomial

    column = jp.Box.standing((-0.19, 1.94), (0.6, 0.6, 0.7), top=0.70, name="column")
    cell = jp.Cell(obstacles=(column,), carried=(0.3, 0.3, 0.15), margin=0.05)
    plan = jp.run_plan(name="laws", law="poly345", samples=250)
    law_record(plan, robot, task, cell, "poly345")
    law_record(plan, robot, task, cell, "poly345", 0.1)  # (the detour's lift: a small program of its own, for both laws)
    for detour in (0.0, 0.2):
        with compile_log() as log:
            other = law_record(plan, robot, task, cell, "poly4567", detour)
        assert other.time.programs == 0 and other.law == "poly4567"
        assert not [name for name, _ in log.names + log.loaded if "polynomial_measures" in name]
    q0, qf, T = np.zeros(4), np.array([1.0, -0.5, 0.25, 2.0]), 1.5
    t = np.linspace(0.0, T, 7)
    for law in PROFILES:
        named, indexed = polynomial(law, q0, qf, T, t), polynomial(law_index(law), q0, qf, T, t)
        for field in ("q", "qd", "qdd", "jerk"):
            np.testing.assert_allclose(np.asarray(getattr(indexed, field)), np.asarray(getattr(named, field)), rtol=1e-14, atol=1e-14)


@pytest.mark.slow  # a whole job or a compile-heavy run of its own: make test-slow
def test_a_result_with_a_cell_draws_its_obstacles_in_the_tool_path_figure(column_moves, tmp_path, monkeypatch):
    import jaxpallet.report.optimize as report

    drawn = []
    real = report.paths_figure
    spy = lambda path, boxes, paths, *a, **k: drawn.append((boxes, paths)) or real(path, boxes, paths, *a, **k)
    monkeypatch.setattr(report, "paths_figure", spy)
    clear = column_moves[2]
    written = report.write_figures(tmp_path, [clear])
    assert tmp_path / "fig19_tool_path.png" in written and (tmp_path / "fig19_tool_path.png").stat().st_size > 20_000
    ((boxes, paths),) = drawn
    assert [b.name for b in boxes] == ["column"] and paths[-1][2] is not None and paths[-1][2].obstacles[0].name == "column"
