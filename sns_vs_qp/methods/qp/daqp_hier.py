"""``daqp-hier``: DAQP's own hierarchical least squares, one call for the whole stack.

``daqp.solve(H, f, A, bupper, blower, sense, break_points=...)`` (called directly:
qpsolvers does not pass break points) with the constraints ordered by priority: the box
(eq. 7) as DAQP's simple bounds and the problem's rows ``G qdd <= h`` (``r`` of them), then
the rows ``J_k qdd = xdd_k - drift_k`` of each level (eq. 1); ``break_points`` holds the
index one past the last constraint of each level, ``[n + r, n + r + m_1, ...]``. DAQP makes
each level soft in turn, minimises its violation in the least-squares sense with the levels
above hardened at their optimal violation, and returns the command and one exit flag for
the whole hierarchy. What makes the comparison with ``qp-lexls`` fair:
:func:`solve_daqp_hier` (Notes).
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Sequence

import numpy as np

from ...problem import Problem
from ...solution import Solution
from ...tolerances import DAQP_SOFT_WEIGHT, QP_ACCURACY, QP_TIME_LIMIT
from ..registry import register
from .answer import least_squares_answer
from .backends import DAQP_INF, DaqpWorkspace, check_backend, check_time_limit, daqp_call, installed_backends
from .level_loop import identity, previous_solution
from .presolve import independent_rows
from .unit_size import UnitProblem, nearest_to_zero


def equal_row_norms(J: np.ndarray, b: np.ndarray, gram: list | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(Q^T J, Q^T b)`` with ``Q`` orthogonal and all rows of ``Q^T J`` of equal norm.

    Givens rotations on the rows: each rotation of a pair (i, j) with
    ``|J_i|^2 >= mean >= |J_j|^2`` sets ``|J_i|^2`` to the mean of the squared row norms
    (``trace(J J^T) / m``), leaves ``|J_i|^2 + |J_j|^2`` and the other rows alone, and row
    i is done; ``m - 1`` rotations suffice. The angles come from the Gram matrix ``J J^T``
    (in Python floats, only the entries of the rows not yet done are kept up to date); the
    rotations are gathered in ``Q^T`` and applied to ``J`` and ``b`` once. One row is
    returned as it is. ``gram``, ``J J^T`` as nested lists, is computed when not given; a
    given one is updated in place (the caller's is not used again).
    """
    m = len(J)
    if m == 1:
        return J, b
    # Python floats: fewer numpy calls on these small arrays (docs/speed.md, *The QP methods' whole call*)
    gram = np.dot(J, J.T).tolist() if gram is None else gram
    norms = [row[k] for k, row in enumerate(gram)]
    target = sum(norms) / m
    rotation: list[Sequence[float]] = list(_unit_rows(m))  # Q^T, row by row, from I (rows replaced, never written)
    todo = list(range(m))
    for _ in range(m - 1):
        i, j = max(todo, key=norms.__getitem__), min(todo, key=norms.__getitem__)
        a, c, g = norms[i], norms[j], gram[i][j]
        if a == c:  # the rows left have equal norms already
            break
        # |cos(th) J_i + sin(th) J_j|^2 = (a + c)/2 + (a - c)/2 cos(2 th) + g sin(2 th) = target
        half = (a - c) / 2.0
        theta = math.atan2(g, half) + math.acos(min(max((target - (a + c) / 2.0) / math.hypot(half, g), -1.0), 1.0))
        cs, sn = math.cos(theta / 2.0), math.sin(theta / 2.0)
        todo.remove(i)
        gram_i, gram_j = gram[i], gram[j]
        for k in todo:  # row j of the Gram matrix, among the rows not done
            gram_j[k] = gram[k][j] = cs * gram_j[k] - sn * gram_i[k]
        norms[j] = gram_j[j] = a + c - target
        rot_i, rot_j = rotation[i], rotation[j]
        rotation[i] = [cs * x + sn * y for x, y in zip(rot_i, rot_j)]
        rotation[j] = [cs * y - sn * x for x, y in zip(rot_i, rot_j)]
    Q_T = np.array(rotation)
    return Q_T.dot(J), Q_T.dot(b)  # contiguous operands: the numbers of ``@`` (docs/speed.md)


@functools.lru_cache(maxsize=32)
def _unit_rows(m: int) -> tuple[tuple[float, ...], ...]:
    """The rows of ``I_m`` as tuples of floats (cached per size, read only)."""
    return tuple(tuple(float(i == j) for j in range(m)) for i in range(m))


@register("daqp-hier", aim="least-squares", keeps_box=True, accuracy=QP_ACCURACY, prepare=installed_backends,
          takes_rows=True)
def solve_daqp_hier(
    problem: Problem,
    time_limit: float = QP_TIME_LIMIT,
    warm_start: Solution | None = None,
) -> Solution:
    """DAQP's hierarchical least squares (module docstring).

    Parameters
    ----------
    time_limit : seconds for the one DAQP call, DAQP's own ``time_limit``; over it, the
        status is ``timeout``.
    warm_start : a previous :class:`~sns_vs_qp.solution.Solution` of a problem of the same
        shape. DAQP starts from the working set of its solve when it kept DAQP's workspace
        (``extras["workspace"]``, a :class:`~sns_vs_qp.methods.qp.backends.daqp.DaqpWorkspace`,
        which the answer of a warm-started call keeps and hands on to the call warm-started
        from it) for the same rows; otherwise from the bounds its command holds (its command
        is DAQP's ``primal_start``), in a new workspace, or in a plain ``daqp.solve`` (no
        workspace) when DAQP has no ``daqp.Model``, no joint is free or there is no row.

    Notes
    -----
    What makes the comparison with ``qp-lexls`` fair:

    - *Row weighting.* DAQP normalises every constraint row, so a level's violation is
      measured as ``sum_i (r_i / |a_i|)^2`` instead of ``|J_k qdd + drift_k - xdd_k|^2``: the two
      differ on a level that cannot be met whose rows have different norms. Each level is
      therefore handed to DAQP as ``Q_k^T J_k qdd = Q_k^T (xdd_k - drift_k)`` with ``Q_k``
      orthogonal and chosen so that all rows of ``Q_k^T J_k`` have the same norm
      (:func:`equal_row_norms`; any symmetric matrix ``J J^T`` is orthogonally similar to one
      with a constant diagonal). The residual norm is unchanged by ``Q_k`` and the common
      normalisation scales the whole level, so DAQP then minimises exactly qp-lexls' task
      error. On a level whose rows already have equal norms (unit rows) ``Q_k = I``.
    - *Dependent rows.* A level's rows are first reduced to independent ones
      (presolve.independent_rows, rank at ``QP_RANK_RTOL``): ``S_r V_r^T qdd = U_r^T b`` keeps
      the level's least squares, and the part of ``b`` no command reaches is a constant of its
      error. DAQP cannot normalise a row of norm 0 (a task whose Jacobian is 0, or rows that
      repeat one another) and reports the whole hierarchy infeasible (exit flag -1); a level
      left with no row is not passed. DAQP's "infeasible" (exit flag -1) is reported as
      ``failed``: every level is soft and the box is not empty, so the hierarchy has a
      solution (it still happens when ``|xdd|`` is about 1e6 times what the box reaches, the
      ``huge`` problems of the hard set: DAQP normalises the rows, so no row
      scaling changes it).
    - *Hessian.* DAQP needs ``H`` positive definite. ``H = I``, weighed against the soft rows'
      violation by DAQP's ``rho_soft = DAQP_SOFT_WEIGHT`` (1e-9; its default 1e-6 gave up task
      error for a shorter command along the weak directions of ill-conditioned tasks), picks
      the smallest command among the least-squares ones, which is what qp-lexls'
      ``LEXLS_REGULARIZATION |qdd|^2`` does.
    - *Units.* The problem is put in the unit size of unit_size.py (fixed joints out, the
      free ones scaled to a box within ``[-1, 1]``, each level's rows divided by its size), so
      that DAQP's absolute tolerances mean the same at every magnitude of the data; the row
      weighting above is applied to the unit-size rows (a common factor per level changes no
      level's least squares).
    - *Accuracy and limits.* DAQP's row of the backend table (``primal_tol``, ``dual_tol``,
      ``time_limit``), the same per-solve time limit as every backend. The command is
      projected into the box (a move of DAQP's accuracy at most, ``extras["projection"]``).

    ``Solution.scales`` are the executed scales (answer.fitted_scale), the status is
    ``optimal`` only when every task is met to ``QP_ACCURACY``
    (answer.least_squares_answer); ``solve_time`` is the wall time of the ``daqp.solve``
    call (of the workspace's setup or update and solve, from a warm start),
    ``extras["build_time"]`` the time to stack the rows.
    """
    daqp = check_backend("daqp")
    check_time_limit(time_limit)
    previous = previous_solution(problem, warm_start)
    unit = UnitProblem(problem)
    n = unit.size
    start = time.perf_counter()
    rows, rhs, lhs, breaks = [], [unit.upper], [unit.lower], [n]
    if unit.G is not None:  # the problem's rows join the box, the first (hard) level
        assert unit.h is not None  # given with G (UnitProblem)
        rows.append(unit.G)
        rhs.append(unit.h)
        lhs.append(np.full(len(unit.h), -DAQP_INF))
        breaks[0] += len(unit.G)
    for task in problem.tasks:
        J, b = unit.least_squares_rows(task)
        gram = J.dot(J.T).tolist()
        reduced = independent_rows(J, b, gram)
        if reduced is not None:  # the rows no command moves are dropped (Notes)
            J, b, _ = reduced
            gram = None
        if len(J):
            J, b = equal_row_norms(J, b, gram)
            rows.append(J)
            rhs.append(b)
            lhs.append(b)
            breaks.append(breaks[-1] + len(J))
    A = np.concatenate(rows) if rows else np.zeros((0, n))
    bupper, blower = np.concatenate(rhs), np.concatenate(lhs)
    layout = (n, *breaks)
    # the answer warm-started from hands its workspace on (one answer holds it at a time)
    workspace = None if previous is None else previous.extras.pop("workspace", None)
    if workspace is not None and workspace.layout == layout:
        build_time = time.perf_counter() - start
        result = workspace.solve(A, bupper, blower, time_limit)
    else:
        arguments = (identity(n).copy(), np.zeros(n), A, bupper, blower, np.zeros(len(bupper), dtype=np.intc))
        break_points = np.array(breaks, dtype=np.intc)
        primal_start = None if previous is None else unit.unit(previous.qdd)
        build_time = time.perf_counter() - start
        if previous is not None and n and len(A) and DaqpWorkspace.available():  # a Model needs a joint and a row
            workspace, result = DaqpWorkspace.setup(daqp, layout, *arguments, break_points, time_limit, primal_start,
                                                    rho_soft=DAQP_SOFT_WEIGHT)
        else:
            workspace = None
            result = daqp_call(daqp, *arguments, time_limit, primal_start, break_points=break_points,
                               rho_soft=DAQP_SOFT_WEIGHT)
    if result.status == "infeasible":  # every level is soft over a box that is not empty: DAQP failed
        result.status = "failed"
    solved = result.status == "optimal"
    if solved:
        assert result.x is not None  # an optimal result has its x (BackendResult)
        x, projection = unit.into_box(result.x)
    else:
        x, projection = nearest_to_zero(unit), 0.0
    qdd = unit.command(x)
    scales, status = least_squares_answer(problem, qdd, [solved] * problem.levels, [result.status])
    level = {"status": result.status, "backend": "daqp", "raw_status": result.raw_status,
             "solve_time": result.solve_time}
    extras = {"build_time": build_time, "levels": [dict(level) for _ in problem.tasks],
              "warm_start": previous is not None, "projection": unit.B * projection,
              "fixed_joints": unit.fixed_joints}
    if solved and workspace is not None:
        extras["workspace"] = workspace
    return Solution(qdd=qdd, scales=scales, status=status, method="daqp-hier", solve_time=result.solve_time,
                    extras=extras)
