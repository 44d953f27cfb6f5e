"""``sns-optimal``: SNS that reaches the largest scale of every level, with the optimality
check of the journal version of SNS (Flacco, De Luca, Khatib, "Control of redundant robots
under hard joint constraints: Saturation in the null space", IEEE TRO 2015).

Each task level runs the loop of :func:`~.sns.sns_task_level` (Algorithm 3 with Algorithms 1
and 2) and checks, where that loop stops, whether its best scale is the largest one; if
not, it enables a saturated joint again and goes on. Algorithm 4 serves the
configuration-space levels unchanged.

*Where the loop stops.* After a pass of best scale ``s_k^*`` saturates the blocking joint,
``J_k P_bar_k`` has lost the rank of ``J_k P_{k-1}``: the command of that pass is a vertex of
the level's feasible set ``{(qdd, s) : J_k qdd + Jdot_k qdot = s xdd_k, the levels above
frozen (eq. 3), lower <= qdd <= upper}`` (7), and no direction keeps every saturated joint
at its bound while the scale grows.

*The check* is the KKT condition of ``max s`` over that set at the vertex, with the bounds
of the saturated joints active: ``lambda`` for eq. (1) and ``mu`` for the saturated joints
must satisfy ``P_{k-1} (J_k^T lambda + mu) = 0`` and ``lambda^T xdd_k = -1``. With ``y`` the
part of ``xdd_k`` outside ``range(J_k P_bar_k)`` (the direction the rank test lost),

    lambda = -y / (y^T xdd_k),    mu = -((I - W_k) P_{k-1})^{#T} P_{k-1} J_k^T lambda,

and the scale is the largest iff every ``mu_i`` has the sign of its bound (``>= 0`` at the
upper bound, ``<= 0`` at the lower one). A saturated joint whose multiplier has the wrong
sign is enabled again (the most negative first) and the loop continues from the vertex: the
step is a simplex step along an edge of the feasible set on which the scale grows. The best
scale is kept throughout, and a level stops after ``max_passes`` passes (default
``2 (n + 1)``; sns_ik caps its loop at ``2 n``).

*Adapted from sns_ik.* The Optimal SNS of the sns_ik library (``osns_velocity_ik.cpp``,
``fosns_velocity_ik.cpp``) works at the velocity level and tests the multipliers of the
minimum-norm problem, ``mu = Ptilde^T qdot`` with ``Ptilde = (I - (J P_bar)^# J)
((I - W) P)^#``, at the scaled solution of each pass. Those decide whether the command is
the shortest one at its scale; whether the scale can grow is decided by the multipliers of
``max s`` above: at the vertex where the loop stops, the minimum-norm multipliers can all
have the right sign while a larger scale exists. Like sns_ik, a level that is not
executed (scale 0) does not restrict the levels below (``P_k = P_{k-1}``), as in the QP
cascade, which freezes nothing for such a level; ``sns`` keeps eq. (3) there.
"""

from __future__ import annotations

import numpy as np

from ...linalg import null_space_update, pinv_rank
from ...problem import Problem, Task
from ...solution import Solution, status_from_scales
from ...tolerances import MULTIPLIER_RTOL, RANK_RTOL, SNS_ACCURACY
from ..registry import Stopwatch, register
from .reference import outside_box, saturation_null_space, sns_configuration_space_level, sns_projection
from .scaling import task_scaling_factor


def wrong_sign_joint(
    task: Task,
    P_prev: np.ndarray,
    W: np.ndarray,
    at_upper: np.ndarray,
    JP_bar: np.ndarray,
    JP_bar_pinv: np.ndarray,
) -> int:
    """The optimality check at a vertex (module docstring): the saturated joint whose
    multiplier ``mu_i`` has the wrong sign, the most negative one, or -1 when there is none
    (the scale is the largest) or when ``xdd_k`` has no part outside ``range(J_k P_bar_k)``
    beyond the rank cut-off ``RANK_RTOL`` (the lost rank does not block the scale: no
    certificate either way).
    """
    xdd = task.xdd
    y = xdd - JP_bar @ (JP_bar_pinv @ xdd)
    if np.linalg.norm(y) <= RANK_RTOL * max(1.0, np.linalg.norm(xdd)):
        return -1
    lam = -y / (y @ xdd)
    S_pinv, _ = pinv_rank(np.where(W[:, None], 0.0, P_prev))  # ((I - W) P_{k-1})^#
    mu = -S_pinv.T @ (P_prev @ (task.J.T @ lam))
    signed = np.where(at_upper, mu, -mu)  # >= 0 is the right sign
    wrong = ~W & (signed < -MULTIPLIER_RTOL * (1.0 + np.max(np.abs(mu))))
    if not wrong.any():
        return -1
    return int(np.flatnonzero(wrong)[np.argmin(signed[wrong])])


def optimal_task_level(
    task: Task,
    qdd_prev: np.ndarray,
    P_prev: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    max_passes: int,
) -> tuple[np.ndarray, float, int, int]:
    """The k-th loop of Algorithm 3 with the optimality check at the vertex where it stops.

    Returns the command, the scale ``s_k`` (0 when the level is not executed: the command is
    then ``qdd_prev``), the passes and the joints enabled again.
    """
    n = len(lower)
    J_norm = np.linalg.norm(task.J, 2)
    rank0 = pinv_rank(task.J @ P_prev, J_norm)[1]

    W = np.ones(n, dtype=bool)
    qdd_N = np.zeros(n)
    at_upper = np.zeros(n, dtype=bool)
    s_star, best, scale = 0.0, None, 0.0
    releases = passes = 0
    while passes < max_passes:
        passes += 1
        qdd_N_bar, P_bar, rank_S = saturation_null_space(P_prev, W, qdd_N)  # eqs. (9)-(10)
        JP_bar = task.J @ P_bar
        JP_bar_pinv, rank = pinv_rank(JP_bar, J_norm)
        if rank < rank0:
            # a vertex when the pass that saturated the last joint was the best one
            i = wrong_sign_joint(task, P_prev, W, at_upper, JP_bar, JP_bar_pinv) if 0.0 < scale == s_star else -1
            if i < 0:
                break
            W[i], qdd_N[i] = True, 0.0
            releases += 1
            continue
        held = rank_S == n - np.count_nonzero(W)
        qdd_bar, a = sns_projection(task, qdd_prev, W, qdd_N, qdd_N_bar, JP_bar_pinv, held)
        exceeded = outside_box(qdd_bar, lower, upper)
        if not exceeded.any():
            return qdd_bar, 1.0, passes, releases
        b = qdd_bar - a
        scale, j = task_scaling_factor(a, b, lower, upper, candidates=W & exceeded)
        if scale > s_star:
            s_star, best = scale, b + scale * a
        if j < 0:
            break
        W[j] = False
        at_upper[j] = qdd_bar[j] > upper[j]
        qdd_N[j] = (upper[j] if at_upper[j] else lower[j]) - qdd_prev[j]
    if best is None:
        return qdd_prev, 0.0, passes, releases
    return best, s_star, passes, releases


def sns_optimal_solve(
    problem: Problem, max_passes: int | None = None
) -> tuple[np.ndarray, np.ndarray, int, int, np.ndarray]:
    """Algorithm 3 with the optimality check over the whole stack: returns ``(qdd, scales,
    iterations, releases, level_qdd)`` (``level_qdd`` as in :func:`~sns_vs_qp.methods.sns.sns_solve`)."""
    n, lower, upper = problem.n, problem.lower, problem.upper
    cap = 2 * (n + 1) if max_passes is None else max_passes
    P = np.eye(n)
    qdd = np.zeros(n)
    scales = np.zeros(problem.levels)
    level_qdd = np.empty((problem.levels, n))
    iterations = releases = 0
    for k, task in enumerate(problem.tasks):
        if task.is_configuration_space:
            qdd_k, scales[k] = sns_configuration_space_level(task, qdd, P, lower, upper)
            iterations += 1
        else:
            qdd_k, scales[k], passes, released = optimal_task_level(task, qdd, P, lower, upper, cap)
            iterations += passes
            releases += released
        if scales[k] > 0.0:
            qdd = qdd_k
            JP = task.J @ P
            P = null_space_update(P, JP, pinv_rank(JP, np.linalg.norm(task.J, 2))[0])  # eq. (3)
        elif k == 0:
            qdd = np.clip(qdd, lower, upper)  # the point of the box nearest to 0
        level_qdd[k] = qdd
    return qdd, scales, iterations, releases, level_qdd


@register("sns-optimal", aim="direction", keeps_box=True, accuracy=SNS_ACCURACY)
def solve_sns_optimal(problem: Problem, max_passes: int | None = None) -> Solution:
    """SNS with the optimality check of the journal version: the largest scale per level.

    Parameters
    ----------
    problem : the problem.
    max_passes : cap on the passes of one task level; default ``2 (n + 1)``.
    """
    with Stopwatch() as sw:
        qdd, scales, iterations, releases, level_qdd = sns_optimal_solve(problem, max_passes)
    return Solution(
        qdd=qdd,
        scales=scales,
        status=status_from_scales(scales),
        method="sns-optimal",
        solve_time=sw.seconds,
        iterations=iterations,
        level_qdd=level_qdd,
        extras={"releases": releases},
    )
