"""The edge cases SNS must handle, each with its numbers."""

from pathlib import Path

import numpy as np
import pytest
from helpers import make_problem

from sns_vs_qp import load_problem, solve
from sns_vs_qp.methods import method_names
from sns_vs_qp.methods.baselines import task_priority
from sns_vs_qp.metrics import bound_violation

SNS_LIKE = ["sns", "tp-scaled"]


def _check(problem, sol):
    assert bound_violation(problem, sol.qdd) <= 1e-9
    assert np.all((sol.scales >= 0) & (sol.scales <= 1))
    assert sol.iterations is None or sol.iterations <= problem.levels * (problem.n + 1)


@pytest.mark.parametrize("method", SNS_LIKE)
def test_a_zero_task_is_met_at_scale_1_by_a_zero_command(method):
    p = make_problem([(np.ones((2, 4)) + np.eye(2, 4), np.zeros(2))], -np.ones(4), np.ones(4))
    sol = solve(p, method)
    _check(p, sol)
    np.testing.assert_array_equal(sol.scales, [1.0])
    np.testing.assert_allclose(sol.qdd, 0.0, atol=1e-15)


def test_zero_task_with_drift_saturates_instead_of_failing():
    # J qdd + drift = 0 needs qdd_1 = qdd_2 = 1.5 by minimum norm; box 1 on joint 1: SNS saturates it
    J = np.array([[1.0, 1.0, 0.0]])
    p = make_problem([(J, [0.0], [-3.0])], np.array([-1.0, -2.0, -1.0]), np.array([1.0, 2.0, 1.0]))
    sol = solve(p, "sns")
    _check(p, sol)
    np.testing.assert_allclose(sol.qdd, [1.0, 2.0, 0.0], atol=1e-12)
    np.testing.assert_array_equal(sol.scales, [1.0])


def test_a_zero_jacobian_column_leaves_its_joint_at_zero():
    J = np.array([[2.0, 0.0, 1.0, 1.0], [1.0, 0.0, -1.0, 2.0]])
    p = make_problem([(J, [6.0, 4.0])], -np.ones(4), np.ones(4))
    sol = solve(p, "sns")
    _check(p, sol)
    assert sol.qdd[1] == 0.0  # the joint the task does not see is never used
    np.testing.assert_allclose(J @ sol.qdd, sol.scales[0] * np.array([6.0, 4.0]), atol=1e-12)
    assert 0 < sol.scales[0] < 1


def test_a_rank_deficient_jacobian_is_scaled_to_its_largest_scale():
    row = np.array([1.0, 2.0, -1.0, 0.5])
    J = np.vstack([row, 2 * row])  # rank 1, consistent xdd
    p = make_problem([(J, [5.0, 10.0])], -np.ones(4), np.ones(4))
    sol = solve(p, "sns")
    _check(p, sol)
    # best scale: |row| reaches row . sign(row) = 4.5 at most, so s = 4.5 / 5
    np.testing.assert_allclose(sol.scales, [0.9], atol=1e-12)
    np.testing.assert_allclose(J @ sol.qdd, 0.9 * np.array([5.0, 10.0]), atol=1e-12)


def test_a_level_that_cannot_be_executed_gets_scale_0_and_keeps_the_levels_above():
    # level 1 puts both joints at their upper bound; level 2 would move along (1, -1)
    p = make_problem([([[1.0, 1.0]], [2.0]), ([[1.0, -1.0]], [1.0])], -np.ones(2), np.ones(2))
    for method in SNS_LIKE:
        sol = solve(p, method)
        _check(p, sol)
        np.testing.assert_array_equal(sol.scales, [1.0, 0.0])
        np.testing.assert_allclose(sol.qdd, [1.0, 1.0], atol=1e-12)
        assert sol.status == "scaled"


def test_a_level_infeasible_through_its_drift_gets_scale_0_and_the_next_runs():
    # level 2: qdd_2 + drift = s xdd needs qdd_2 = 3 + s > 1 for every s: not executed
    p = make_problem(
        [([[1.0, 0.0, 0.0]], [0.5]), ([[0.0, 1.0, 0.0]], [1.0], [-3.0]), ([[0.0, 0.0, 1.0]], [0.25])],
        -np.ones(3), np.ones(3),
    )
    sol = solve(p, "sns")
    _check(p, sol)
    np.testing.assert_array_equal(sol.scales, [1.0, 0.0, 1.0])
    np.testing.assert_allclose(sol.qdd, [0.5, 0.0, 0.25], atol=1e-12)


def test_every_joint_saturated_gives_the_scale_the_box_allows():
    p = make_problem([([[1.0, 1.0, 1.0]], [10.0])], -np.ones(3), np.ones(3))
    sol = solve(p, "sns")
    _check(p, sol)
    np.testing.assert_allclose(sol.qdd, [1.0, 1.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(sol.scales, [0.3], atol=1e-12)


def test_nothing_feasible_at_all_is_infeasible_with_a_zero_command():
    # the top level's drift alone needs qdd = 5: no scale and no saturation helps
    p = make_problem([([[1.0, 0.0]], [1.0], [-5.0])], -np.ones(2), np.ones(2))
    sol = solve(p, "sns")
    _check(p, sol)
    assert sol.status == "infeasible" and sol.scales[0] == 0.0
    np.testing.assert_array_equal(sol.qdd, [0.0, 0.0])


def test_in_a_box_without_zero_a_level_not_executed_gives_the_box_point_nearest_zero():
    p = make_problem([([[1.0, 0.0]], [1.0], [-5.0])], np.array([0.5, -1.0]), np.array([1.0, 1.0]))
    for method in SNS_LIKE:
        sol = solve(p, method)
        _check(p, sol)
        np.testing.assert_array_equal(sol.qdd, [0.5, 0.0])


def test_disabled_joint_the_null_space_above_cannot_move_independently():
    """Level 1 ties joints 1 and 2 (q1 = q2); level 2 saturates joint 2, whose narrower box
    then drags joint 1 along. The loop ends, and the command stays in the box."""
    lower, upper = np.array([-1.0, -0.5, -1.0]), np.array([1.0, 0.5, 1.0])
    p = make_problem([([[1.0, -1.0, 0.0]], [0.0]), ([[1.0, 0.0, 1.0]], [3.0])], lower, upper)
    sol = solve(p, "sns")
    _check(p, sol)
    assert abs(sol.qdd[0] - sol.qdd[1]) <= 1e-12  # level 1 kept
    # best: joints 1, 2 at 0.5 (joint 2's bound), joint 3 at 1: x2 = 1.5 = 0.5 * 3
    np.testing.assert_allclose(sol.scales, [1.0, 0.5], atol=1e-12)
    np.testing.assert_allclose(sol.qdd, [0.5, 0.5, 1.0], atol=1e-12)


def test_joint_fixed_by_a_higher_level_is_never_moved():
    # level 1 fixes joint 1 at its bound; level 2 would like to move it further
    p = make_problem([([[1.0, 0.0, 0.0]], [1.0]), ([[1.0, 1.0, 1.0]], [6.0])], -np.ones(3), np.ones(3))
    sol = solve(p, "sns")
    _check(p, sol)
    np.testing.assert_allclose(sol.qdd, [1.0, 1.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(sol.scales, [1.0, 0.5], atol=1e-12)


def test_remark_1_every_level_feasible_equals_task_priority():
    rng = np.random.default_rng(5)
    J1, J2 = rng.standard_normal((2, 6)), rng.standard_normal((1, 6))
    p = make_problem([(J1, [0.1, -0.2], [0.05, 0.0]), (J2, [0.3]), (np.eye(6), 0.1 * np.ones(6))],
                     -np.ones(6), np.ones(6))
    sol = solve(p, "sns")
    qdd, _, _ = task_priority(p)
    np.testing.assert_allclose(sol.qdd, qdd, atol=1e-12)
    np.testing.assert_array_equal(sol.scales, [1.0, 1.0, 1.0])
    assert sol.status == "optimal"


def test_configuration_space_task_skips_joints_saturated_above():
    # Algorithm 4: joint 1 is saturated by level 1, so the CS task must not touch it
    p = make_problem([([[1.0, 1.0, 0.0]], [3.0]), (np.eye(3), [5.0, 0.5, 0.5])],
                     np.array([-1.0, -2.0, -1.0]), np.array([1.0, 2.0, 1.0]))
    sol = solve(p, "sns")
    _check(p, sol)
    np.testing.assert_allclose(sol.qdd[:2], [1.0, 2.0], atol=1e-12)
    np.testing.assert_allclose(sol.qdd[2], 0.5, atol=1e-12)


DATA = Path(__file__).parent / "data"


@pytest.mark.parametrize("method", ["sns", "sns-fast", "sns-optimal"])
def test_an_ill_conditioned_pass_does_not_leave_the_box(method):
    """S2 at t ~ 0.9 s (one level, box +-A_max, desired acceleration 4,400 m/s^2): after joints
    4 and 6 saturate, J P_bar is a few ulps above the rank cut-off, the third pass's b and a
    reach 1e10 and b + s a cancels to a command 8.6e-7 outside the box, for a scale 2e-13 above
    the second pass's. That gain is a tie: the second pass's command is kept (sns-optimal runs
    the same loop, and the rank is not lost there: no vertex step)."""
    if method not in method_names():
        pytest.skip(f"{method} is not registered")
    problem = load_problem(DATA / "s2_ill_conditioned_pass.json")
    sol = solve(problem, method)
    _check(problem, sol)
    np.testing.assert_allclose(sol.scales, [0.000352742346070198], rtol=0, atol=1e-12)
