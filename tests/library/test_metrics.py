"""The metrics on hand-made cases."""

import numpy as np
import pytest
from helpers import make_problem

from sns_vs_qp import Task, solve
from sns_vs_qp.metrics import (
    agrees,
    bound_violation,
    direction_error,
    lexicographic_gap,
    priority_kept,
    scaled_residual,
    task_error,
    two_sided_row_use,
)
from sns_vs_qp.problem_sets import make_set
from sns_vs_qp.robots import LWR4

TASK = Task(J=np.array([[1.0, 0.0], [0.0, 2.0]]), xdd=np.array([2.0, 2.0]), drift=np.array([0.0, 1.0]))


def test_task_error_and_scaled_residual():
    qdd = np.array([1.0, 0.5])  # achieved (1, 2)
    assert task_error(TASK, qdd) == 1.0
    assert scaled_residual(TASK, qdd, 0.5) == np.linalg.norm([0.0, 1.0])
    assert scaled_residual(TASK, np.array([2.0, 0.5]), 1.0) == 0.0


def test_direction_error_is_the_angle_to_xdd_and_zero_at_rest():
    assert direction_error(TASK, np.array([2.0, 0.5])) == 0.0  # achieved (2, 2): same direction
    np.testing.assert_allclose(direction_error(TASK, np.array([1.0, 0.5])), np.arccos(3 / np.sqrt(10)))
    assert direction_error(TASK, np.array([0.0, -0.5])) == 0.0  # achieved 0: no direction


def test_bound_violation_is_the_largest_excess_over_the_box():
    p = make_problem([(np.eye(2), np.zeros(2))], -np.ones(2), np.ones(2))
    assert bound_violation(p, np.array([0.5, -1.0])) == 0.0
    assert bound_violation(p, np.array([1.25, -1.5])) == 0.5


def test_lexicographic_gap_first_level_decides():
    gap, level = lexicographic_gap(np.array([1.0, 0.2]), np.array([1.0, 0.5]))
    assert level == 1 and np.isclose(gap, -0.3)
    gap, level = lexicographic_gap(np.array([0.9, 1.0]), np.array([1.0, 0.5]))
    assert level == 0 and np.isclose(gap, -0.1)  # better at level 2 does not count
    assert lexicographic_gap(np.array([1.0, 0.5 + 1e-8]), np.array([1.0, 0.5])) == (0.0, -1)


def test_agrees_within_agree_tol_and_priority_kept_when_no_worse():
    assert agrees(1.0, 1.0 + 5e-7) and not agrees(1.0, 1.0 + 2e-6)
    assert agrees(100.0, 100.0 + 5e-5, size=100.0)
    assert priority_kept(1.0, 1.0, 0.0) and priority_kept(0.9, 1.0, 0.0)
    assert not priority_kept(1.1, 1.0, 0.0)


def test_two_sided_row_use_is_the_largest_distance_from_the_middle_over_the_half_width():
    box = (-10 * np.ones(2), 10 * np.ones(2))
    A = np.array([[1.0, 2.0], [0.0, 1.0]])  # lo = (-1, -4) <= A qdd <= hi = (3, 0): middle (1, -2), half 2
    p = make_problem([(np.eye(2), np.zeros(2))], *box, G=np.vstack([A, -A]), h=np.array([3.0, 0.0, 1.0, 4.0]))
    assert two_sided_row_use(p, np.array([5.0, -2.0])) == 0.0  # A qdd = (1, -2)
    assert two_sided_row_use(p, np.array([1.0, 0.0])) == 1.0  # (1, 0): 0 / 2 and 2 / 2
    assert two_sided_row_use(p, np.array([-3.0, 0.0])) == 2.0  # (-3, 0): 4 / 2 and 2 / 2
    assert np.isnan(two_sided_row_use(p, np.full(2, np.nan)))


@pytest.mark.parametrize("rows", [
    None,  # no rows
    {"G": np.array([[1.0, 0.0], [0.0, 1.0]]), "h": np.ones(2)},  # not [A; -A]
    {"G": np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]]), "h": np.ones(3)},  # odd
    {"G": np.array([[1.0, 0.0], [-1.0, 0.0]]), "h": np.array([1.0, -1.0])},  # hi = lo
])
def test_two_sided_row_use_is_nan_without_paired_rows(rows):
    p = make_problem([(np.eye(2), np.zeros(2))], -np.ones(2), np.ones(2), **(rows or {}))
    assert np.isnan(two_sided_row_use(p, np.zeros(2)))


def test_on_lwr_torque_two_sided_row_use_is_the_largest_torque_over_its_limit():
    robot, rng = LWR4(), np.random.default_rng(3)
    for p in make_set("lwr-torque", 40, 0):
        q, qdot = p.meta["q"], p.meta["qdot"]
        M, n, T_max = robot.mass_matrix(q), robot.nonlinear_effects(q, qdot), robot.torque_limits
        for qdd in (solve(p, "qp-cascade").qdd, solve(p, "sns").qdd, p.lower + rng.random(p.n) * (p.upper - p.lower)):
            assert two_sided_row_use(p, qdd) == pytest.approx(np.max(np.abs(M @ qdd + n) / T_max), rel=1e-12)
