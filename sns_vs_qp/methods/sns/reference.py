"""``sns``: the multi-task SNS algorithm at the acceleration level (Algorithms 1-4).

Written to be read beside the paper: the names are the paper's (``W``, ``qdd_N``,
``P_bar``, ``s_star`` ...), each step cites its equation. Plain numpy; ``sns-fast`` is
the compiled twin.

Choices where the paper is silent, each kept in this module:

- *Rank test.* A level stops saturating joints when ``rank(J_k P_bar_k)`` drops below
  ``rank(J_k P_{k-1})`` (the paper writes ``< m_k``, the same thing for a level of full
  rank; the generalisation lets a rank-deficient ``J_k`` saturate joints too).
- *Most critical joint.* Algorithm 2's ``argmin S_max`` taken over the joints that are
  still enabled and exceed their bounds (for a feasible scale this is the paper's choice;
  it keeps the choice defined when the scale is 0). No such joint: the level stops.
- *Box guarantee.* Algorithm 2 runs over all joints, disabled ones included (their
  ``a_i`` is 0): a saturation that the null space of the levels above cannot realise
  yields scale 0 and is never kept.
- *A level not executed* (best scale 0) leaves the command of the levels above; for the
  first level that command is the point of the box nearest to 0 (0 itself whenever the
  box holds it). The projector is still updated by eq. (3), so lower levels never change
  ``J_k qdd`` of a level above.
- *Iterations.* Each pass of a level's loop either stops or disables one more joint, so
  a level takes at most ``n + 1`` passes: ``iterations <= l (n + 1)``.
- *Round-off takes no decision.* While ``(I - W) P_{k-1}`` has full rank, eq. (9) puts every
  disabled joint exactly at its saturation value and ``a_i = 0`` there: the command holds
  them so, where an ill-conditioned ``(J_k P_bar_k)^#`` would move them off by more than
  the box tolerance. Algorithm 2 reads the near-ties of round-off as ties
  (:func:`~.scaling.task_scaling_factor`). A pass replaces the best command
  ``b + s_k^* a`` only when its scale is larger by more than ``SCALE_ATOL`` (a gain within
  round-off is a tie, kept by the earlier pass) and its command lies in the box: as joints
  saturate, ``J_k P_bar_k`` can come within a few ulps of the rank cut-off, and then ``b``
  and ``a`` reach ~1e10 and ``b + s a`` cancels to a command that is off the box by 1e-6
  (S2, scale ~3.5e-4, at no gain of scale). In exact arithmetic neither rule changes the
  answer (Algorithm 2's command is in the box, and an equal scale keeps the first pass).
  This is what lets ``sns-fast``, whose arithmetic differs, take the same decisions.
"""

from __future__ import annotations

import numpy as np

from ...linalg import null_space_update, pinv_rank
from ...problem import Problem, Task
from ...solution import Solution, status_from_scales
from ...tolerances import SCALE_ATOL, SNS_ACCURACY, box_slack
from ..registry import Stopwatch, register
from .scaling import task_scaling_factor


def outside_box(qdd: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Joints where ``qdd`` exceeds the box (7) beyond the box tolerance."""
    return (qdd < lower - box_slack(lower)) | (qdd > upper + box_slack(upper))


def saturation_null_space(P_prev: np.ndarray, W: np.ndarray, qdd_N: np.ndarray):
    """The auxiliary configuration-space task of the saturated joints (eqs. 9-10).

    Returns ``(qdd_N_bar, P_bar, rank)``: ``qdd_N_bar = ((I - W) P_{k-1})^# qdd_N`` drives
    the disabled joints to their saturation values through the null space of the levels
    above, and ``P_bar = (I - ((I - W) P_{k-1})^#) P_{k-1}`` (eq. 10) is the projector left
    to the level; it reaches them all when ``rank((I - W) P_{k-1})`` is the number of
    disabled joints. ``W`` is the boolean diagonal of the selection matrix (True = enabled).
    """
    S = np.where(W[:, None], 0.0, P_prev)  # (I - W) P_{k-1}
    S_pinv, rank = pinv_rank(S)
    return S_pinv @ qdd_N, null_space_update(P_prev, S, S_pinv), rank


def sns_projection(
    task: Task,
    qdd_prev: np.ndarray,
    W: np.ndarray,
    qdd_N: np.ndarray,
    qdd_N_bar: np.ndarray,
    JP_bar_pinv: np.ndarray,
    held: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """The SNS projection equations (9) of one pass, in the form Algorithm 2 takes.

    Returns ``(qdd_bar, a)``: the command ``qdd_bar_k = qdd_tilde_k + (J_k P_bar_k)^# (xdd_k -
    Jdot_k qdot - J_k qdd_tilde_k)`` with ``qdd_tilde_k = qdd_{k-1} + qdd_N_bar_k``, and
    ``a = (J_k P_bar_k)^# xdd_k``; at scale s the command is ``b + s a``, ``b = qdd_bar_k - a``.
    With ``held`` (``(I - W) P_{k-1}`` of full rank) eq. (9) puts the disabled joints exactly at
    their saturation values ``qdd_{k-1} + qdd_N`` with ``a_i = 0``, and so does the result.
    """
    qdd_tilde = qdd_prev + qdd_N_bar
    qdd_bar = qdd_tilde + JP_bar_pinv @ (task.xdd - task.drift - task.J @ qdd_tilde)
    a = JP_bar_pinv @ task.xdd
    if held:
        qdd_bar[~W], a[~W] = qdd_prev[~W] + qdd_N[~W], 0.0
    return qdd_bar, a


def sns_task_level(
    task: Task,
    qdd_prev: np.ndarray,
    P_prev: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> tuple[np.ndarray, float, int]:
    """The k-th loop of Algorithm 3 (Algorithm 1 when k = 1) for a task level.

    Returns the command ``qdd_bar_k``, the scale ``s_k`` (0 when the level is not
    executed: the command is then ``qdd_prev``) and the number of passes.
    """
    n = len(lower)
    J = task.J
    J_norm = np.linalg.norm(J, 2)
    JP_pinv, rank0 = pinv_rank(J @ P_prev, J_norm)

    W = np.ones(n, dtype=bool)
    qdd_N = np.zeros(n)
    qdd_N_bar = np.zeros(n)
    JP_bar_pinv = JP_pinv
    held = False
    s_star, best = 0.0, None
    passes = 0
    while True:
        passes += 1
        qdd_bar, a = sns_projection(task, qdd_prev, W, qdd_N, qdd_N_bar, JP_bar_pinv, held)
        exceeded = outside_box(qdd_bar, lower, upper)
        if not exceeded.any():
            return qdd_bar, 1.0, passes
        b = qdd_bar - a
        scale, j = task_scaling_factor(a, b, lower, upper, candidates=W & exceeded)
        if scale > s_star + SCALE_ATOL:  # eq. (9) at scale s_k^*: b + s_k^* a
            candidate = b + scale * a
            if not outside_box(candidate, lower, upper).any():  # round-off of an ill-conditioned pass
                s_star, best = scale, candidate
        if j < 0:
            break
        W[j] = False
        qdd_N[j] = (upper[j] if qdd_bar[j] > upper[j] else lower[j]) - qdd_prev[j]
        qdd_N_bar, P_bar, rank_S = saturation_null_space(P_prev, W, qdd_N)
        held = rank_S == n - np.count_nonzero(W)
        JP_bar_pinv, rank = pinv_rank(J @ P_bar, J_norm)
        if rank < rank0:
            break
    if best is None:
        return qdd_prev, 0.0, passes
    return best, s_star, passes


def sns_configuration_space_level(
    task: Task,
    qdd_prev: np.ndarray,
    P_prev: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> tuple[np.ndarray, float]:
    """Algorithm 4: simplified SNS for a configuration-space task ``J = I`` (eq. 11).

    Every joint saturated by the levels above is disabled at once, the task
    ``qdd_CS = xdd`` is projected by ``P_bar_CS = (I - ((I - W_CS) P_{k-1})^#) P_{k-1}``
    and scaled by one call of Algorithm 2. A drift, if given, is compensated in ``b``.
    """
    at_bound = ~outside_box(qdd_prev, lower, upper) & (
        (qdd_prev <= lower + box_slack(lower)) | (qdd_prev >= upper - box_slack(upper))
    )
    W_CS = ~at_bound
    S = np.where(W_CS[:, None], 0.0, P_prev)
    S_pinv, _ = pinv_rank(S)
    P_CS = null_space_update(P_prev, S, S_pinv)
    a = P_CS @ task.xdd
    b = qdd_prev - P_CS @ task.drift
    scale, _ = task_scaling_factor(a, b, lower, upper)
    if scale <= 0.0:
        return qdd_prev, 0.0
    return b + scale * a, scale


def sns_solve(problem: Problem) -> tuple[np.ndarray, np.ndarray, int, np.ndarray]:
    """Algorithm 3 over the whole stack: returns ``(qdd_SNS, scales, iterations, level_qdd)``,
    ``level_qdd[k]`` the command after task k, the answer to the stack cut after k (the
    loop over tasks never goes back)."""
    n, lower, upper = problem.n, problem.lower, problem.upper
    P = np.eye(n)
    qdd = np.zeros(n)
    scales = np.zeros(problem.levels)
    level_qdd = np.empty((problem.levels, n))
    iterations = 0
    for k, task in enumerate(problem.tasks):
        fallback = np.clip(qdd, lower, upper) if k == 0 else qdd
        if task.is_configuration_space:
            qdd_k, scales[k] = sns_configuration_space_level(task, qdd, P, lower, upper)
            iterations += 1
        else:
            qdd_k, scales[k], passes = sns_task_level(task, qdd, P, lower, upper)
            iterations += passes
        qdd = qdd_k if scales[k] > 0.0 else fallback
        level_qdd[k] = qdd
        JP = task.J @ P
        P = null_space_update(P, JP, pinv_rank(JP, np.linalg.norm(task.J, 2))[0])  # eq. (3)
    return qdd, scales, iterations, level_qdd


@register("sns", aim="direction", keeps_box=True, accuracy=SNS_ACCURACY)
def solve_sns(problem: Problem) -> Solution:
    """Multi-task SNS (Algorithm 3 with Algorithms 1, 2 and 4), plain numpy."""
    with Stopwatch() as sw:
        qdd, scales, iterations, level_qdd = sns_solve(problem)
    return Solution(
        qdd=qdd,
        scales=scales,
        status=status_from_scales(scales),
        method="sns",
        solve_time=sw.seconds,
        iterations=iterations,
        level_qdd=level_qdd,
    )
