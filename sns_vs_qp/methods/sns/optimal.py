"""``sns-optimal``: SNS that reaches the largest scale of every level, with the optimality
check of the journal version of SNS (Flacco, De Luca, Khatib, "Control of redundant robots
under hard joint constraints: Saturation in the null space", IEEE TRO 2015).

It runs the level loop of ``sns`` (:func:`~.reference.sns_task_level`, Algorithm 3 with
Algorithms 1 and 2, its acceptance and round-off rules included) with one step added, the
*vertex step* of that module: where the loop would stop at a vertex, the check below may
enable a saturated joint again, and the loop goes on. Algorithm 4 serves the
configuration-space levels unchanged. The choice that differs from ``sns`` (a level is
capped at ``max_passes`` passes) is kept with the others in :mod:`~.reference`.
``sns-fast`` with ``optimal=True`` is the compiled twin (:mod:`~.kernel`, the same answers:
docs/methods.md, *sns-fast with optimal=True*).

*Where the loop stops.* After a pass of best scale ``s_k^*`` saturates the blocking joint,
``J_k P_bar_k`` has lost the rank of ``J_k P_{k-1}``: the command of that pass is a vertex of
the level's feasible set ``{(qdd, s) : J_k qdd + Jdot_k qdot = s xdd_k, the levels above
frozen (eq. 3), lower <= qdd <= upper}`` (7), and no direction keeps every saturated joint
at its bound while the scale grows.

*The check* is the KKT condition of ``max s`` over that set at the vertex, with the bounds
of the saturated joints active: ``lambda`` for eq. (1) and ``mu`` for the saturated joints
must satisfy ``P_{k-1} (J_k^T lambda + mu) = 0`` and ``lambda^T xdd_k = -1``. With ``y`` the
part of ``xdd_k`` outside ``range(J_k P_bar_k)`` (the direction the rank test lost), ::

    lambda = -y / (y^T xdd_k),    mu = -((I - W_k) P_{k-1})^{#T} P_{k-1} J_k^T lambda,

and the scale is the largest iff every ``mu_i`` has the sign of its bound (``>= 0`` at the
upper bound, ``<= 0`` at the lower one). A saturated joint whose multiplier has the wrong
sign is enabled again (the most negative first) and the loop continues from the vertex: the
step is a simplex step along an edge of the feasible set on which the scale grows. The best
scale is kept throughout (sns_ik caps its loop at ``2 n`` passes; here ``2 (n + 1)``).

*Adapted from sns_ik.* The Optimal SNS of the sns_ik library works at the velocity level and
tests the multipliers of the minimum-norm problem, ``mu = Ptilde^T qdot`` with ``Ptilde = (I -
(J P_bar)^# J) ((I - W) P)^#``, at the scaled solution of each pass. Those decide whether the
command is the shortest one at its scale; whether the scale can grow is decided by the
multipliers of ``max s`` above: at the vertex where the loop stops, the minimum-norm
multipliers can all have the right sign while a larger scale exists. Unlike sns_ik, a level
that is not executed still restricts the levels below by eq. (3), as in ``sns``
(:mod:`~.reference`, *A level not executed*).
"""

from __future__ import annotations

import numpy as np

from ...linalg import pinv_rank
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
    """The vertex step of ``sns-optimal`` (:data:`~.reference.VertexStep`): the optimality
    check at a vertex (module docstring). Returns the saturated joint whose multiplier
    ``mu_i`` has the wrong sign, the most negative one, or -1 when there is none (the scale
    is the largest) or when ``xdd_k`` has no part outside ``range(J_k P_bar_k)`` beyond the
    rank cut-off ``RANK_RTOL`` (the lost rank does not block the scale: no certificate
    either way).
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


@register("sns-optimal", aim="direction", keeps_box=True, accuracy=SNS_ACCURACY)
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
