"""``sns-optimal``: SNS that reaches the largest scale of every level, with the optimality
check of the journal version of SNS (Flacco, De Luca, Khatib, "Control of redundant robots
under hard joint constraints: Saturation in the null space", IEEE TRO 2015).

It runs the level loop of ``sns`` (:func:`~.reference.sns_task_level`, Algorithm 3 with
Algorithms 1 and 2, its acceptance and round-off rules included) with one step added, the
*vertex step* (:func:`wrong_sign_joint`): where the loop would stop at a vertex, the KKT
check of the largest scale may enable a saturated joint again, and the loop goes on.
Algorithm 4 serves the configuration-space levels unchanged; a level is capped at
``max_passes`` passes. Adapted from the Optimal SNS of the sns_ik library (velocity level);
unlike it, a level not executed still restricts the levels below by eq. (3), as in ``sns``.
``sns-fast`` with ``optimal=True`` is the compiled twin (docs/methods.md, *sns-optimal*).
"""

from __future__ import annotations

import numpy as np

from ...linalg import load_lapack, pinv_rank
from ...problem import Problem, Task
from ...solution import Solution
from ...timing import Stopwatch
from ...tolerances import MULTIPLIER_RTOL, RANK_RTOL, SNS_ACCURACY
from ..registry import register
from .reference import sns_solve, stack_solution


def wrong_sign_joint(
    task: Task,
    P_prev: np.ndarray,
    W: np.ndarray,
    at_upper: np.ndarray,
    JP_bar: np.ndarray,
    JP_bar_pinv: np.ndarray,
) -> int:
    r"""The vertex step of ``sns-optimal`` (:data:`~.reference.VertexStep`): the optimality
    check at a vertex.

    After a pass of best scale ``s_k^*`` saturates the blocking joint, ``J_k P_bar_k`` has lost
    the rank of ``J_k P_{k-1}``: the command is a vertex of the level's feasible set ``{(qdd, s) :
    J_k qdd + Jdot_k qdot = s xdd_k, the levels above frozen (eq. 3), lower <= qdd <= upper}``
    (7). The check is the KKT condition of ``max s`` over that set at the vertex, the bounds of
    the saturated joints active: ``lambda`` for eq. (1) and ``mu`` for the saturated joints
    satisfy ``P_{k-1} (J_k^T lambda + mu) = 0`` and ``lambda^T xdd_k = -1``. With ``y`` the part
    of ``xdd_k`` outside ``range(J_k P_bar_k)``,

    .. math::

        \lambda = -\frac{y}{y^T \ddot x_k}, \qquad
        \mu = -\left(((I - W_k) P_{k-1})^{\#}\right)^T P_{k-1} J_k^T \lambda,

    and the scale is the largest iff every ``mu_i`` has the sign of its bound (``>= 0`` at the
    upper bound, ``<= 0`` at the lower one, within ``MULTIPLIER_RTOL``). Enabling the joint of
    the most negative one is a simplex step along an edge on which the scale grows. Why not
    sns_ik's test (the multipliers of the minimum-norm problem, ``mu = Ptilde^T qdot``): they
    decide whether the command is the shortest at its scale, not whether the scale can grow.

    Parameters
    ----------
    task : Task
        The level, ``J_k`` and ``xdd_k``.
    P_prev : numpy.ndarray
        (n, n) ``P_{k-1}``, the projector of the levels above.
    W : numpy.ndarray
        (n,) bool, the diagonal of the selection matrix ``W_k`` (True = enabled).
    at_upper : numpy.ndarray
        (n,) bool, which bound each saturated joint is at.
    JP_bar, JP_bar_pinv : numpy.ndarray
        ``J_k P_bar_k`` and its pseudoinverse at the vertex.

    Returns
    -------
    int
        The saturated joint of the most negative wrong-signed multiplier, or -1 when there is
        none (the scale is the largest) or when ``xdd_k`` has no part outside
        ``range(J_k P_bar_k)`` beyond ``RANK_RTOL`` (the lost rank does not block the scale).
    """
    xdd = task.xdd
    y = xdd - JP_bar @ (JP_bar_pinv @ xdd)
    if np.linalg.norm(y) <= RANK_RTOL * max(1.0, float(np.linalg.norm(xdd))):
        return -1
    lam = -y / (y @ xdd)
    S_pinv = pinv_rank(np.where(W[:, None], 0.0, P_prev)).pinv  # ((I - W) P_{k-1})^#
    mu = -S_pinv.T @ (P_prev @ (task.J.T @ lam))
    signed = np.where(at_upper, mu, -mu)  # >= 0 is the right sign
    wrong = ~W & (signed < -MULTIPLIER_RTOL * (1.0 + np.max(np.abs(mu))))
    if not wrong.any():
        return -1
    return int(np.flatnonzero(wrong)[np.argmin(signed[wrong])])


@register("sns-optimal", aim="direction", keeps_box=True, accuracy=SNS_ACCURACY, prepare=load_lapack)
def solve_sns_optimal(problem: Problem, max_passes: int | None = None) -> Solution:
    """SNS with the optimality check of the journal version: the largest scale per level.

    Parameters
    ----------
    problem : the problem.
    max_passes : cap on the passes of one task level; default ``2 (n + 1)``
        (:func:`~.reference.default_max_passes`).
    """
    with Stopwatch() as sw:
        result = sns_solve(problem, vertex_step=wrong_sign_joint, max_passes=max_passes)
    return stack_solution(result, "sns-optimal", sw.seconds, releases=result.releases)
