"""The 3-4-5 law against eq 59."""

import numpy as np

import jaxpallet as jp

# eq 59: coefficients of t⁰, t³, t⁴, t⁵ for waist, shoulder, elbow.
EQ_59 = np.array(
    [
        [0.9828, 0.3203, -0.1373, 0.0157],
        [1.0251, 0.0296, -0.0127, 0.0014],
        [2.6202, -0.0974, 0.0417, -0.0048],
    ]
)


def test_poly345_reproduces_eq_59_from_tables_9_10(task):
    # The paper computed eq 59 from the 4-digit angles of Tables 9/10: from them, every
    # coefficient rounds to the printed 4 decimals exactly.
    q0, qf = np.array([0.9828, 1.0251, 2.6202]), np.array([2.3562, 1.1519, 2.2028])
    c = np.asarray(jp.poly345_coefficients(q0, qf, task.duration))
    np.testing.assert_array_equal(c[:, 1:3], 0.0)
    np.testing.assert_array_equal(np.round(c[:, [0, 3, 4, 5]], 4), EQ_59)


def test_poly345_of_the_task_matches_eq_59(task, boundary):
    # From the task poses by inverse kinematics the angles carry more digits; the elbow's
    # t³ term is then -0.097350 (printed -0.0974): agreement to one unit in the 4th decimal.
    q0, qf = boundary
    c = np.asarray(jp.poly345_coefficients(q0, qf, task.duration))[:3]
    np.testing.assert_allclose(c[:, [0, 3, 4, 5]], EQ_59, atol=1e-4, rtol=0)


def test_poly345_is_rest_to_rest_and_consistent(task, boundary):
    q0, qf = boundary
    T = float(task.duration)
    m = jp.poly345(q0, qf, T, np.array([0.0, T]))
    np.testing.assert_allclose(np.asarray(m.q), np.stack([q0, qf]), atol=1e-15)
    np.testing.assert_allclose(np.asarray(m.qd), 0.0, atol=1e-15)
    np.testing.assert_allclose(np.asarray(m.qdd), 0.0, atol=1e-15)
    # Derivatives agree with the polynomial coefficients.
    c = np.asarray(jp.poly345_coefficients(q0, qf, T))
    t = np.linspace(0.0, T, 7)
    for j in range(4):
        p = np.polynomial.Polynomial(c[j])
        mm = jp.poly345(q0, qf, T, t)
        np.testing.assert_allclose(np.asarray(mm.q[:, j]), p(t), atol=1e-12)
        np.testing.assert_allclose(np.asarray(mm.qd[:, j]), p.deriv(1)(t), atol=1e-12)
        np.testing.assert_allclose(np.asarray(mm.qdd[:, j]), p.deriv(2)(t), atol=1e-12)
        np.testing.assert_allclose(np.asarray(mm.jerk[:, j]), p.deriv(3)(t), atol=1e-12)
