"""Torque-shaped boxes (Sect. IV-A): the guaranteed one holds its promise, the paper's does not."""

import itertools

import numpy as np
import pytest

from sns_vs_qp.problem_sets.lwr import LWRSetParameters, lwr_state
from sns_vs_qp.robots import LWR4
from sns_vs_qp.robots.lwr4 import Q0
from sns_vs_qp.robots.state import state_box
from sns_vs_qp.robots.torque_box import guaranteed_torque_box, paper_torque_box, worst_case_torque
from sns_vs_qp.tolerances import EXACT_RTOL, TORQUE_RTOL

ROBOT = LWR4()
T_MAX = ROBOT.torque_limits


def lwr_states(count, seed):
    params = LWRSetParameters(seed=seed)
    for i in range(count):
        q, qdot, _ = lwr_state(params, ROBOT.limits, np.random.default_rng([seed, i]))
        yield q, qdot


def corners(lo, hi):
    return np.array([np.where(bits, hi, lo) for bits in itertools.product([False, True], repeat=len(lo))])


def test_worst_case_torque_is_the_worst_corner():
    for q, qdot in lwr_states(5, seed=11):
        M, n = ROBOT.mass_matrix(q), ROBOT.nonlinear_effects(q, qdot)
        lo, hi = paper_torque_box(M, n, T_MAX)
        brute = np.max(np.abs([ROBOT.torque(q, qdot, qdd) for qdd in corners(lo, hi)]), axis=0)
        worst = worst_case_torque(M, n, lo, hi)
        np.testing.assert_allclose(worst, brute, rtol=0, atol=EXACT_RTOL * worst.max())


def test_guaranteed_box_holds_on_1000_lwr_states():
    rng = np.random.default_rng(12)
    limit = T_MAX * (1 + TORQUE_RTOL)
    for q, qdot in lwr_states(1000, seed=12):
        M, n = ROBOT.mass_matrix(q), ROBOT.nonlinear_effects(q, qdot)
        lo, hi = guaranteed_torque_box(M, n, T_MAX)
        assert np.all(lo < hi)
        assert np.all(worst_case_torque(M, n, lo, hi) <= limit)
        # the problem's box (intersected with eqs. 5-6) is inside it; check corners by inverse dynamics
        p_lo, p_hi = state_box(ROBOT, q, qdot, "torque-guaranteed")
        assert np.all(lo <= p_lo) and np.all(p_hi <= hi)
        for qdd in np.where(rng.random((4, 7)) < 0.5, p_lo, p_hi):
            assert np.all(np.abs(ROBOT.torque(q, qdot, qdd)) <= limit)


def test_paper_box_breaks_the_torque_limits_at_q0():
    M, n = ROBOT.mass_matrix(Q0), ROBOT.nonlinear_effects(Q0, np.zeros(7))
    lo, hi = paper_torque_box(M, n, T_MAX)
    assert np.all(lo <= hi)
    assert np.any(worst_case_torque(M, n, lo, hi) > T_MAX * 2)
    # its defining corners M^-1 (+-T_max - n) need exactly +-T_max
    for sign in (1, -1):
        corner = np.linalg.solve(M, sign * T_MAX - n)
        np.testing.assert_allclose(M @ corner + n, sign * T_MAX, rtol=EXACT_RTOL)


def test_with_a_diagonal_inertia_both_boxes_are_the_exact_one():
    M, n, T = np.diag([2.0, 0.5, 0.1]), np.array([1.0, -0.2, 0.0]), np.array([10.0, 4.0, 1.0])
    exact = ((-T - n) / np.diag(M), (T - n) / np.diag(M))
    for box in (paper_torque_box, guaranteed_torque_box):
        for got, want in zip(box(M, n, T), exact):
            np.testing.assert_allclose(got, want, rtol=EXACT_RTOL)


def test_paper_box_is_sorted_where_a_min_exceeds_a_max():
    M = np.array([[1.0, 0.9], [0.9, 1.0]])
    T, n = np.array([1.0, 3.0]), np.zeros(2)
    assert np.linalg.solve(M, T)[0] < 0  # unsorted, A_min,0 > A_max,0
    lo, hi = paper_torque_box(M, n, T)
    assert np.all(lo < hi)
    np.testing.assert_allclose(hi, np.abs(np.linalg.solve(M, T)), rtol=EXACT_RTOL)


@pytest.mark.parametrize("box", ["torque-paper", "torque-guaranteed"])
def test_torque_boxes_are_intersected_with_the_range_bound(box):
    q = ROBOT.limits.q_max.copy() * 0.5
    q[1] = ROBOT.limits.q_max[1]  # joint 2 on its upper limit, at rest: eq. (6) allows no qdd > 0
    lo, hi = state_box(ROBOT, q, np.zeros(7), box)
    assert hi[1] == 0.0 and lo[1] < 0.0
