"""The metrics on hand-made cases."""

import numpy as np
from helpers import make_problem

from sns_vs_qp import Task
from sns_vs_qp.metrics import (
    agrees,
    bound_violation,
    direction_error,
    lexicographic_gap,
    priority_kept,
    scaled_residual,
    task_error,
)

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
