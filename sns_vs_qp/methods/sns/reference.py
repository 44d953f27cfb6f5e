"""``sns``: the multi-task SNS algorithm at the acceleration level (Algorithms 1-4), and the
level loop ``sns-optimal`` shares with it.

Written to be read beside the paper: the names are the paper's (``W``, ``qdd_N``,
``P_bar``, ``s_star`` ...), each step cites its equation. Plain numpy; ``sns-fast`` is the
compiled twin. One level loop (:func:`sns_task_level`: Algorithm 3 with Algorithms 1 and 2,
eqs. 9-10) and one stack loop (:func:`sns_solve`, eq. 3) serve ``sns`` and ``sns-optimal``
(:mod:`~sns_vs_qp.methods.sns.optimal`), which adds a *vertex step* to the level loop;
:func:`sns_configuration_space_level` is Algorithm 4 (eq. 11).

The choices where the paper is silent (the rank test, the vertex step, the most critical
joint, the box guarantee, the rank rule, the direction rule, the priority guard, a level not
executed, the cap on passes, no decision left to round-off) are made here, each in the
function that makes it; docs/methods.md, *Where the paper is silent*, lists them.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from ...linalg import Pseudoinverse, load_lapack, null_space_update, pinv_rank, spectral_norm
from ...problem import Problem, Task
from ...solution import Solution, status_from_scales
from ...timing import Stopwatch
from ...tolerances import BOX_ATOL, SCALE_ATOL, SNS_ACCURACY, box_slack
from ..registry import register
from .scaling import followed_scales, keeps_levels, read_line, task_scaling_factor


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
    S_pinv, rank = pinv_rank(S)[:2]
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

    Returns ``(b, a)``: at scale s eq. (9) commands ``qdd_bar_k = qdd_tilde_k + (J_k P_bar_k)^#
    (s xdd_k - Jdot_k qdot - J_k qdd_tilde_k) = b + s a`` with ``qdd_tilde_k = qdd_{k-1} +
    qdd_N_bar_k``, so ``a = (J_k P_bar_k)^# xdd_k`` and ``b`` is the command at s = 0 (computed as
    such, not as ``qdd_bar_k - a``, which would lose ``eps |a|`` when ``|xdd_k|`` is large).
    With ``held`` (``(I - W) P_{k-1}`` of full rank) eq. (9) puts the disabled joints exactly at
    their saturation values ``qdd_{k-1} + qdd_N`` with ``a_i = 0``, and so does the result.
    """
    qdd_tilde = qdd_prev + qdd_N_bar
    b = qdd_tilde - JP_bar_pinv @ (task.drift + task.J @ qdd_tilde)
    a = JP_bar_pinv @ task.xdd
    if held:
        b[~W], a[~W] = qdd_prev[~W] + qdd_N[~W], 0.0
    return b, a


class LevelResult(NamedTuple):
    """What one level of Algorithm 3 gives."""

    qdd: np.ndarray  #: the command after the level (``qdd_{k-1}`` when it is not executed)
    scale: float  #: the task scaling factor ``s_k``; 0 when the level is not executed
    passes: int  #: evaluations of eq. (9) and Algorithm 2
    releases: int = 0  #: saturated joints enabled again by the vertex step


def default_max_passes(n: int, vertex_step: bool) -> int:
    """The cap on a task level's passes when none is given.

    A pass is one evaluation of eq. (9) and Algorithm 2. Without a vertex step each pass
    either stops or disables one more joint, so a level takes at most ``n + 1`` passes, a
    cap never reached (``iterations <= l (n + 1)``); a vertex step enables joints again, so
    the cap is ``2 (n + 1)`` (sns_ik caps its loop at ``2 n``).

    Parameters
    ----------
    n : int
        The number of joints.
    vertex_step : bool
        Whether the level loop runs a vertex step (``sns-optimal``).

    Returns
    -------
    int
        The cap on the passes of one task level.
    """
    return (2 if vertex_step else 1) * (n + 1)


#: The vertex step (:func:`sns_task_level`): ``(task, P_{k-1}, W, at_upper, J_k P_bar_k,
#: (J_k P_bar_k)^#) -> i``, a saturated joint to enable again, or -1 to stop at the vertex.
#: ``at_upper[i]`` says which bound a disabled joint i is saturated at.
VertexStep = Callable[[Task, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray], int]


def sns_task_level(
    task: Task,
    qdd_prev: np.ndarray,
    P_prev: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    JP: Pseudoinverse,
    J_norm: float,
    vertex_step: VertexStep | None = None,
    max_passes: int | None = None,
) -> LevelResult:
    """The k-th loop of Algorithm 3 (Algorithm 1 when k = 1) for a task level.

    Each pass evaluates eq. (9) and scales it by Algorithm 2; the loop ends when the command
    is in the box (scale 1), when no enabled joint exceeds its bounds, or by the rank test.
    It returns the best command kept, or ``qdd_{k-1}`` at scale 0 when there is none. The
    choices where the paper is silent (docs/methods.md):

    - *Rank test*: the level stops saturating joints when ``rank(J_k P_bar_k)`` drops below
      ``rank(J_k P_{k-1})`` (the paper's ``< m_k``, the same for a level of full rank), so
      that a rank-deficient ``J_k`` saturates joints too.
    - *Vertex step*: where the rank test would stop after a pass whose scale is the best so
      far (within ``SCALE_ATOL``, so that round-off does not decide whether the check runs),
      that pass's command is a vertex of the level's feasible set. ``sns`` stops there
      (Algorithm 1); ``vertex_step`` may enable a saturated joint again, and the loop goes
      on with ``P_bar_k`` (eq. 10) and the rank test recomputed.
    - *Most critical joint*: Algorithm 2's ``argmin S_max`` over the enabled joints that
      exceed their bounds (the paper's choice for a feasible scale, and defined at scale 0);
      no such joint: the level stops.
    - *Box guarantee*: Algorithm 2 runs over all joints, disabled ones included (their
      ``a_i`` is 0), so that a saturation the null space above cannot realise gives scale 0.
    - *The direction rule*: the scale is taken within :func:`~.scaling.followed_scales`.
    - *Round-off takes no decision*: a pass replaces the best command ``b + s_k^* a`` only
      when its scale is larger by more than ``SCALE_ATOL`` (a gain within round-off is a tie,
      kept by the earlier pass) and its command lies in the box: as joints saturate, ``J_k
      P_bar_k`` can come within a few ulps of the rank cut-off, where ``b`` and ``a`` grow
      large and ``b + s a`` cancels to a command off the box. In exact arithmetic neither
      rule changes the answer; they let ``sns-fast``, whose arithmetic differs, take the
      same decisions.

    Parameters
    ----------
    task, qdd_prev, P_prev : the level, and the command ``qdd_{k-1}`` and projector
        ``P_{k-1}`` of the levels above.
    lower, upper : the box of eq. (7).
    JP, J_norm : ``pinv_rank(J_k P_{k-1}, |J_k|)`` and ``|J_k|`` (the stack loop computes
        them once for the level and for eq. (3)).
    vertex_step : None for ``sns`` (stop where the rank is lost); the optimality check of
        ``sns-optimal`` otherwise (*Vertex step* above).
    max_passes : cap on the passes; default :func:`default_max_passes`.
    """
    n = len(lower)
    J = task.J
    JP_bar_pinv, rank0 = JP.pinv, JP.rank
    within = followed_scales(task, qdd_prev, JP)  # the direction rule
    cap = default_max_passes(n, vertex_step is not None) if max_passes is None else max_passes

    W = np.ones(n, dtype=bool)
    at_upper = np.zeros(n, dtype=bool)
    qdd_N = np.zeros(n)
    qdd_N_bar = np.zeros(n)
    held = False
    s_star, best = 0.0, None
    passes = releases = 0
    while within is not None and passes < cap:
        passes += 1
        b, a = sns_projection(task, qdd_prev, W, qdd_N, qdd_N_bar, JP_bar_pinv, held)
        a, b = read_line(a, b, lower, upper)
        qdd_bar = b + a  # eq. (9) at s_k = 1
        exceeded = outside_box(qdd_bar, lower, upper)
        if not exceeded.any() and within[0] <= 1.0 <= within[1]:
            return LevelResult(qdd_bar, 1.0, passes, releases)
        scale, j = task_scaling_factor(a, b, lower, upper, candidates=W & exceeded, within=within)
        if scale > s_star + SCALE_ATOL:  # eq. (9) at scale s_k^*: b + s_k^* a
            candidate = b + scale * a
            if not outside_box(candidate, lower, upper).any():  # round-off of an ill-conditioned pass
                s_star, best = scale, candidate
        if j < 0:
            break
        W[j] = False  # saturate the most critical joint
        at_upper[j] = qdd_bar[j] > upper[j]
        qdd_N[j] = (upper[j] if at_upper[j] else lower[j]) - qdd_prev[j]
        while True:  # eqs. (9)-(10) for the new W, and the rank test
            qdd_N_bar, P_bar, rank_S = saturation_null_space(P_prev, W, qdd_N)
            JP_bar = J @ P_bar
            JP_bar_pinv, rank = pinv_rank(JP_bar, J_norm)[:2]
            at_vertex = rank < rank0 and 0.0 < scale >= s_star - SCALE_ATOL  # the rank lost after a best pass
            if vertex_step is None or not at_vertex:
                break
            i = vertex_step(task, P_prev, W, at_upper, JP_bar, JP_bar_pinv)
            if i < 0:
                break
            W[i], qdd_N[i] = True, 0.0  # enable joint i again: the loop goes on from the vertex
            releases += 1
        if rank < rank0:  # Algorithm 1 stops: the best command so far
            break
        held = rank_S == n - np.count_nonzero(W)
    if best is None:
        return LevelResult(qdd_prev, 0.0, passes, releases)
    return LevelResult(best, s_star, passes, releases)


def sns_configuration_space_level(
    task: Task,
    qdd_prev: np.ndarray,
    P_prev: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    free: int,
) -> LevelResult:
    """Algorithm 4: simplified SNS for a configuration-space task ``J = I`` (eq. 11).

    Every joint saturated by the levels above is disabled at once, the task
    ``qdd_CS = xdd`` is projected by ``P_bar_CS = (I - ((I - W_CS) P_{k-1})^#) P_{k-1}``
    and scaled by one call of Algorithm 2. A drift, if given, is compensated in ``b``.
    ``free`` is ``rank P_{k-1}``: when the saturated rows have that rank, ``P_bar_CS`` is 0
    and the level moves nothing (the computed projector would be round-off, of the order of
    ``eps cond(S) |xdd|``, which must not move the levels above).
    """
    at_bound = ~outside_box(qdd_prev, lower, upper) & (
        (qdd_prev <= lower + box_slack(lower)) | (qdd_prev >= upper - box_slack(upper))
    )
    W_CS = ~at_bound
    S = np.where(W_CS[:, None], 0.0, P_prev)
    S_pinv, rank_S, dropped, _ = pinv_rank(S)
    P_CS = np.zeros_like(P_prev) if rank_S >= free else null_space_update(P_prev, S, S_pinv)
    a = P_CS @ task.xdd
    b = qdd_prev - P_CS @ task.drift
    if dropped * (np.linalg.norm(task.xdd) + np.linalg.norm(task.drift)) <= BOX_ATOL:
        a[at_bound], b[at_bound] = 0.0, qdd_prev[at_bound]  # eq. (10) keeps them where they are
    a, b = read_line(a, b, lower, upper)
    scale, _ = task_scaling_factor(a, b, lower, upper)
    if scale <= 0.0:
        return LevelResult(qdd_prev, 0.0, 1)
    return LevelResult(b + scale * a, scale, 1)


class StackResult(NamedTuple):
    """What Algorithm 3 gives over the whole stack."""

    qdd: np.ndarray  #: ``qdd_SNS``
    scales: np.ndarray  #: ``s_k`` per level
    iterations: int  #: passes over all levels
    releases: int  #: joints enabled again by the vertex step over all levels
    level_qdd: np.ndarray  #: ``level_qdd[k]``, the command after level k


def sns_solve(
    problem: Problem,
    vertex_step: VertexStep | None = None,
    max_passes: int | None = None,
) -> StackResult:
    """Algorithm 3 over the whole stack.

    ``level_qdd[k]`` is the command after task k, the answer to the stack cut after k (the
    loop over tasks never goes back). ``vertex_step`` and ``max_passes`` go to
    :func:`sns_task_level`. A level's command is taken only when it keeps the levels above
    (:func:`~.scaling.keeps_levels`, the priority guard), else the level is not executed. A
    level not executed (best scale 0) leaves the command of the levels above (for the first
    level, the point of the box nearest to 0) and still restricts the levels below by eq.
    (3), so that lower levels never change ``J_k qdd`` of a level above, executed or not:
    the error of a level stays the error of the stack cut after it.

    Parameters
    ----------
    problem : Problem
        The stack and its box.
    vertex_step : VertexStep, optional
        The vertex step of ``sns-optimal``; None for ``sns``.
    max_passes : int, optional
        Cap on the passes of one task level; default :func:`default_max_passes`.

    Returns
    -------
    StackResult
        The command, the scales, the passes and releases, and the command after each level.
    """
    n, lower, upper = problem.n, problem.lower, problem.upper
    P = np.eye(n)
    qdd = np.zeros(n)
    scales = np.zeros(problem.levels)
    level_qdd = np.empty((problem.levels, n))
    iterations = releases = 0
    free = n  # rank P_{k-1}
    for k, task in enumerate(problem.tasks):
        J_norm = spectral_norm(task.J)
        JP = task.J @ P
        JP_split = pinv_rank(JP, J_norm)  # the level's, and eq. (3)'s
        if task.is_configuration_space:
            level = sns_configuration_space_level(task, qdd, P, lower, upper, free)
        else:
            level = sns_task_level(task, qdd, P, lower, upper, JP_split, J_norm, vertex_step, max_passes)
        scales[k] = level.scale
        iterations += level.passes
        releases += level.releases
        if level.scale > 0.0 and not keeps_levels(problem.tasks, scales, level.qdd, k):
            scales[k] = 0.0  # the priority guard: the step would change a level above
        if scales[k] > 0.0:
            qdd = level.qdd
        elif k == 0:
            qdd = np.clip(qdd, lower, upper)  # the point of the box nearest to 0
        level_qdd[k] = qdd
        P = null_space_update(P, JP, JP_split.pinv)  # eq. (3)
        free -= JP_split.rank
    return StackResult(qdd, scales, iterations, releases, level_qdd)


def stack_solution(result: StackResult, method: str, solve_time: float, **extras) -> Solution:
    """The :class:`~sns_vs_qp.solution.Solution` of a stack loop's result."""
    return Solution(
        qdd=result.qdd,
        scales=result.scales,
        status=status_from_scales(result.scales),
        method=method,
        solve_time=solve_time,
        iterations=result.iterations,
        level_qdd=result.level_qdd,
        extras=extras,
    )


@register("sns", aim="direction", keeps_box=True, accuracy=SNS_ACCURACY, prepare=load_lapack)
def solve_sns(problem: Problem) -> Solution:
    """Multi-task SNS (Algorithm 3 with Algorithms 1, 2 and 4), plain numpy."""
    with Stopwatch() as sw:
        result = sns_solve(problem)
    return stack_solution(result, "sns", sw.seconds)
