"""sns-fast gives the answers of sns: 10,000 seeded random problems, larger ones (n = 28 and
100), and the cases that take each of its fallbacks to the SVD; the factorisations it
updates as joints saturate equal what they stand for."""

import numpy as np
import pytest
from helpers import TIE_SHARE, compare_family, decision_difference, make_problem

from sns_vs_qp import solve
from sns_vs_qp.linalg import pinv_rank
from sns_vs_qp.methods.sns import fast, kernel
from sns_vs_qp.methods.sns.kernel import Workspace
from sns_vs_qp.problem_sets.paper_4r import PAPER_4R_ANSWERS
from sns_vs_qp.problem_sets.random import random_set
from sns_vs_qp.tolerances import RANK_RTOL

COUNT = 10_000


def _compare(problems):
    """``compare_family`` of ``sns-fast`` against ``sns``: no answer differs, and at most
    ``TIE_SHARE`` of the problems reach it by another path (docs/tests.md)."""
    problems = list(problems)
    differences, ties, _ = compare_family(problems, lambda p: solve(p, "sns"), lambda p: solve(p, "sns-fast"))
    assert not differences, f"{len(differences)} of {len(problems)}: {differences[:5]}"
    assert len(ties) <= TIE_SHARE * len(problems), f"{len(ties)} of {len(problems)} take another path: {ties[:5]}"


@pytest.mark.slow
def test_equals_sns_on_10000_random_problems():
    _compare(random_set(count=COUNT, seed=7))


@pytest.mark.slow
@pytest.mark.parametrize(("n", "count"), [(28, 40), (100, 6)])
def test_equals_sns_on_large_problems(n, count):
    """Tens of saturations per level: the updated factorisations stay those of ``sns``."""
    problems = random_set(count=count, seed=n, n_min=n, n_max=n)
    _compare(problems)
    assert max(solve(p, "sns-fast").iterations for p in problems) > n // 2  # many joints did saturate


def _factor_rows(rng, n, m):
    """A work space whose plane ``_JP_BAR`` holds m random rows, factored by ``_qr_rows``; and
    the bound ``sigma_low`` it returns."""
    space = Workspace(n, (m,), (False,))
    mats = space.mats
    A = rng.standard_normal((m, n))
    mats[kernel._JP_BAR, :m] = A
    sigma_low, _ = kernel._qr_rows(mats, kernel._JP_BAR, m, n, kernel._Q, kernel._R, kernel._R_INV,
                                   mats[kernel._MATS], kernel._V)
    return mats, A, sigma_low


@pytest.mark.parametrize("m", [4, 5])  # Q is rotated two rows at a time, and one more for an odd m
@pytest.mark.parametrize("bound", ["inverse", "rho"])
@pytest.mark.parametrize("inside", [False, True])
def test_qr_update_removes_a_direction(inside, bound, m):
    """``_qr_remove_direction``: ``Q^T R = (I - u u^T) A^T`` with orthonormal rows of Q and an
    upper triangular R; its bound ``sigma_low <= sigma_min <= r_min`` is ``1 / |R^{-1}|_F`` (and
    ``R^{-1}`` in its plane) when ``rho`` times the bound before does not exceed ``tol``, that
    product otherwise; a u in the row space of A loses a rank (``r_min`` ~ 0)."""
    rng = np.random.default_rng(5)
    n = 12
    mats, A, before = _factor_rows(rng, n, m)
    u = A.T @ rng.standard_normal(m) if inside else rng.standard_normal(n)
    u /= np.linalg.norm(u)
    mats[kernel._Q_S, 0] = u
    Q_before = mats[kernel._Q, :m].copy()
    rho = np.linalg.norm(u - Q_before.T @ (Q_before @ u))
    tol = np.inf if bound == "inverse" else 0.0
    sigma_low, r_min = kernel._qr_remove_direction(mats, m, n, mats[kernel._MATS], 0, 0, 0.0, before, tol)
    Q, R = mats[kernel._Q, :m], np.triu(mats[kernel._R, :m, :m])
    np.testing.assert_allclose(Q @ Q.T, np.eye(m), atol=1e-14)
    np.testing.assert_allclose(Q.T @ R, (np.eye(n) - np.outer(u, u)) @ A.T, atol=1e-13)
    sigma = np.linalg.svd(A - np.outer(A @ u, u), compute_uv=False)
    if inside:
        assert r_min < 1e-13 * sigma[0] and sigma_low < 1e-13 * sigma[0]
        return
    if bound == "inverse":
        np.testing.assert_allclose(np.triu(mats[kernel._R_INV, :m, :m]), np.linalg.inv(R), rtol=1e-12, atol=1e-14)
        assert sigma_low == pytest.approx(1 / np.linalg.norm(np.linalg.inv(R)), rel=1e-12)
    else:
        assert sigma_low == pytest.approx(before * rho, rel=1e-12)
    assert sigma_low <= sigma[-1] * (1 + 1e-12) and sigma[-1] <= r_min * (1 + 1e-12)


def test_the_pseudoinverse_by_forward_substitution_is_pinv():
    """``_apply_qr_pinv`` applies ``A^# = Q^T R^{-T}`` of ``_qr_rows`` to two vectors at once."""
    rng = np.random.default_rng(6)
    n, m = 12, 5
    mats, A, _ = _factor_rows(rng, n, m)
    vecs = mats[kernel._MATS]
    x, x2 = rng.standard_normal(m), rng.standard_normal(m)
    vecs[kernel._X_TASK, :m], vecs[kernel._XDD, :m] = x, x2
    kernel._apply_qr_pinv(mats, m, n, vecs, kernel._X_TASK, kernel._B, kernel._XDD, kernel._A)
    np.testing.assert_allclose(vecs[kernel._B, :n], np.linalg.pinv(A) @ x, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(vecs[kernel._A, :n], np.linalg.pinv(A) @ x2, rtol=1e-12, atol=1e-14)


def test_saturated_rows_of_a_projector_keep_their_qr_factorisation():
    """``_append_saturated_row`` reads its first Gram-Schmidt coefficients from ``Q_S`` (the rows
    of ``Q_S`` lie in the range of ``P_{k-1}``): still ``Q_S^T R_S = S^T`` with orthonormal rows,
    also past the point where the second pass runs (most of ``range(P_{k-1})`` saturated)."""
    rng = np.random.default_rng(8)
    n = 10
    U, _ = np.linalg.qr(rng.standard_normal((n, 3)))
    P = np.eye(n) - U @ U.T  # rank 7
    space = Workspace(n, (1,), (False,))
    mats = space.mats
    mats[kernel._P, :n] = P
    joints = rng.permutation(n)[:7]  # all of range(P): the last row keeps less than half its norm
    for k, j in enumerate(joints):
        kernel._append_saturated_row(mats, mats[kernel._MATS], j, k, n)
    Q_S, R_S = mats[kernel._Q_S, :7], np.triu(mats[kernel._R_S, :7, :7])
    np.testing.assert_allclose(Q_S @ Q_S.T, np.eye(7), atol=1e-14)
    np.testing.assert_allclose(Q_S.T @ R_S, P[joints].T, atol=1e-14)
    assert np.any(np.abs(np.diag(R_S)) < 0.5 * np.linalg.norm(P[joints], axis=1))  # the second pass ran


def _orthonormal_rows(rng, rows, cols):
    q, _ = np.linalg.qr(rng.standard_normal((cols, rows)))
    return q.T


def _edge_problems():
    rng = np.random.default_rng(11)
    row = np.array([1.0, 2.0, -1.0, 0.5])
    # sigma_3 = 7e-10: below the cut-off 1e-10 |J| = 1e-9, inside the band of the
    # Gram-Schmidt bounds [1e-10 |J|_F / sqrt(3), 1e-10 |J|_F] = [6.5e-10, 1.1e-9]
    J_band = _orthonormal_rows(rng, 3, 3).T @ np.diag([10.0, 5.0, 7e-10]) @ _orthonormal_rows(rng, 3, 7)
    return {
        "J rank deficient": make_problem([(np.vstack([row, 2 * row]), [5.0, 10.0])], -np.ones(4), np.ones(4)),
        "singular value in the band": make_problem(
            [(J_band, [30.0, -20.0, 10.0]), (rng.standard_normal((2, 7)), [1.0, 2.0])], -np.ones(7), np.ones(7)
        ),
        # the saturated joints 1 and 3 have dependent rows of P_1: the SVD of S
        "dependent saturations": make_problem(
            [([[-1.0, 0.0, -2.0]], [-0.74]), ([[-1.0, 2.0, 2.0]], [-1.0], [-5.85])],
            np.array([-0.8, -1.3, -1.4]),
            np.array([1.1, 0.5, 0.4]),
        ),
        "joint fixed above": make_problem(
            [([[1.0, 0.0, 0.0]], [1.0]), ([[1.0, 1.0, 1.0]], [6.0])], -np.ones(3), np.ones(3)
        ),
        "configuration space first": make_problem(
            [(np.eye(4), [3.0, -0.5, 0.2, 2.0]), (rng.standard_normal((1, 4)), [1.0])], -np.ones(4), np.ones(4)
        ),
        "configuration space between tasks": make_problem(
            [
                (rng.standard_normal((2, 6)), [4.0, -3.0], [0.5, 0.0]),
                (np.eye(6), rng.standard_normal(6)),
                (rng.standard_normal((1, 6)), [2.0]),
            ],
            -np.ones(6),
            np.ones(6),
        ),
        # more joints at their bounds than P_1 has rank: the SVD of S in Algorithm 4
        "configuration space, joints at bounds": make_problem(
            [(rng.standard_normal((3, 5)), [40.0, -30.0, 20.0]), (np.eye(5), np.ones(5))], -np.ones(5), np.ones(5)
        ),
        "not executed, box without 0": make_problem(
            [([[1.0, 0.0]], [1.0], [-5.0]), ([[0.0, 1.0]], [0.5])], np.array([0.5, -1.0]), np.array([1.0, 1.0])
        ),
        "zero task": make_problem([(np.ones((2, 4)) + np.eye(2, 4), np.zeros(2))], -np.ones(4), np.ones(4)),
    }


@pytest.mark.parametrize("name", list(_edge_problems()))
def test_equals_sns_on_the_fallbacks(name):
    problem = _edge_problems()[name]
    assert decision_difference(problem, solve(problem, "sns"), solve(problem, "sns-fast")) is None


def test_the_band_case_is_a_rank_decision():
    """The band problem's level 1 has rank 2 by the cut-off; its third singular value is
    within the Gram-Schmidt bounds, so that only the SVD can take that decision."""
    J = _edge_problems()["singular value in the band"].tasks[0].J
    assert pinv_rank(J, np.linalg.norm(J, 2))[1] == 2
    sigma = np.linalg.svd(J, compute_uv=False)
    fro = np.linalg.norm(J)
    assert RANK_RTOL * fro / np.sqrt(3) < sigma[-1] < RANK_RTOL * fro


def test_paper_4r_gives_the_answer_of_sns(paper_4r):
    qdd, scales = PAPER_4R_ANSWERS["sns"]
    sol = solve(paper_4r, "sns-fast")
    np.testing.assert_allclose(sol.qdd, qdd, atol=1e-12)
    np.testing.assert_array_equal(sol.scales, scales)


def test_compiled_once_and_timed_apart():
    """One compiled kernel serves every problem (no compilation inside a solve), and the
    copy of the problem into the work space is timed apart from the solve."""
    for problem in random_set(count=20, seed=3):
        sol = solve(problem, "sns-fast")
        assert sol.method == "sns-fast" and sol.solve_time > 0.0 and sol.extras["build_time"] > 0.0
    assert len(kernel._sns_kernel.signatures) == 1


def test_one_work_space_serves_every_problem_of_a_shape(lwr_one_shape):
    """Answers do not depend on what the work space held before: the same problem solved
    after others of its shape, and in a work space filled with NaN, gives the same bits."""
    problems = lwr_one_shape
    first = solve(problems[0], "sns-fast")
    for problem in problems[1:]:
        solve(problem, "sns-fast")
    again = solve(problems[0], "sns-fast")
    space = fast._workspace(problems[0])
    assert all(fast._workspace(p) is space for p in problems)
    space.mats[...] = np.nan
    space.index[kernel._INDEX_OPTIMAL : kernel._INDEX_ROWS] = 10**9  # the options and the releases
    space.index[kernel._INDEX_ROWS + 2 * space.levels + 1 :] = 10**9  # the saturated joints
    poisoned = solve(problems[0], "sns-fast")
    for sol in (again, poisoned):
        assert sol.qdd.tobytes() == first.qdd.tobytes() and sol.scales.tobytes() == first.scales.tobytes()
        assert sol.level_qdd.tobytes() == first.level_qdd.tobytes() and sol.iterations == first.iterations


def test_answers_are_the_callers_own():
    """Each solve returns new arrays (the work space is reused, the answer is not)."""
    p, q = random_set(count=2, seed=9)
    a = solve(p, "sns-fast")
    kept = a.qdd.copy()
    solve(q, "sns-fast")
    assert np.array_equal(a.qdd, kept) and np.array_equal(a.level_qdd[-1], a.qdd)
