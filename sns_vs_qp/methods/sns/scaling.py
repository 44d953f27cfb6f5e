"""Algorithm 2: the task scaling factor at the acceleration level, and the scales at which a
command of eq. (9) follows its task (the direction rule of :mod:`.reference`), and the guard
that a level's command keeps the levels above it (the priority guard)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ...linalg import Pseudoinverse
from ...problem import Task
from ...tolerances import DIRECTION_RTOL, PRIORITY_RTOL, SCALE_ATOL, SNS_RANK_RTOL, box_slack

EPS = float(np.finfo(np.float64).eps)


def read_line(a: np.ndarray, b: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The line ``b + s a`` of a pass as Algorithm 2 takes it, round-off read as what it stands for.

    A component ``a_i`` within ``SCALE_ATOL max|a|`` of 0 is 0: the pass does not move joint i
    (relative only: a command of 1e-12 for a task whose ``J_k`` is 1e12 is what it is). A
    ``b_i`` within the box tolerance of a bound (:func:`~sns_vs_qp.tolerances.box_slack`) is on
    it, so that a joint saturated by a previous step does not read as a violation; for a joint
    the pass does not move, the tolerance grows by ``SCALE_ATOL max|b|``, the round-off of
    ``b`` alike (both come out of the same pseudoinverse, and ``|b|`` is large when the line
    passes far from the box). Returns the line as read; the command of a scale is ``b + s a``
    on it.
    """
    zero = np.abs(a) <= SCALE_ATOL * np.max(np.abs(a), initial=0.0)
    slack = np.where(zero, SCALE_ATOL * np.max(np.abs(b), initial=0.0), 0.0)
    on_lower, on_upper = np.abs(b - lower) <= box_slack(lower) + slack, np.abs(b - upper) <= box_slack(upper) + slack
    return np.where(zero, 0.0, a), np.where(on_lower, lower, np.where(on_upper, upper, b))


def task_scaling_factor(
    a: np.ndarray,
    b: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    candidates: np.ndarray | None = None,
    within: tuple[float, float] = (-np.inf, np.inf),
) -> tuple[float, int]:
    """Algorithm 2 (getTaskScalingFactor): the largest ``s`` in [0, 1] with
    ``lower <= b + s a <= upper``, and the most critical joint.

    For each joint ``S_min,i = (Qdd_min,i - b_i)/a_i`` and ``S_max,i = (Qdd_max,i - b_i)/a_i``
    (swapped when ``a_i < 0``); ``s_max = min_i S_max,i``, ``s_min = max_i S_min,i``; the
    scale is 0 when ``s_min > s_max``, ``s_max < 0`` or ``s_min > 1``, else ``min(s_max, 1)``.

    The line is taken as :func:`read_line` gives it. A component ``a_i = 0`` sets no limit
    when ``b_i`` is inside its bounds and makes the level infeasible (scale 0, ``S_max,i =
    -inf``) when it is not: no division by zero, no NaN. A scale at or below ``SCALE_ATOL``
    is round-off and returned as 0.

    Two more decisions are kept from round-off. ``S_min,i`` is taken on the box widened by
    its tolerance, so that a single feasible scale (``s_min = s_max``, as below a level
    that left one command) is not lost to the last bit. ``S_max,i`` within ``SCALE_ATOL``
    of the smallest are a tie, and the most critical joint is the first candidate of the tie
    (joints left at their bounds by the levels above tie at the scale where the line meets
    the command of those levels).

    Parameters
    ----------
    a, b : the command is ``b + s a`` (read by :func:`read_line`).
    lower, upper : the box of eq. (7).
    candidates : joints that may be returned as the most critical one (Algorithm 3 passes
        the enabled joints that exceed their bounds); all joints when None.
    within : the scales that follow the task (:func:`followed_scales`): ``s_min`` and
        ``s_max`` are taken within them.

    Returns
    -------
    scale : the task scaling factor in [0, 1].
    critical : index of the first candidate whose ``S_max,i`` ties with the smallest, or -1
        when there is no candidate.
    """
    lower_slack, upper_slack = box_slack(lower), box_slack(upper)
    inside = (b >= lower) & (b <= upper)
    zero = a == 0.0
    safe_a = np.where(zero, 1.0, a)
    s_min = np.where(a < 0, upper + upper_slack - b, lower - lower_slack - b) / safe_a  # widened box
    s_max = np.where(a < 0, lower - b, upper - b) / safe_a
    s_min = np.where(zero, np.where(inside, -np.inf, np.inf), s_min)
    s_max = np.where(zero, np.where(inside, np.inf, -np.inf), s_max)

    smax = min(float(np.min(s_max)), within[1])
    smin = max(float(np.max(s_min)), within[0])
    scale = 0.0 if (smin > smax or smax < 0.0 or smin > 1.0) else min(smax, 1.0)
    if scale <= SCALE_ATOL:  # a scale at round-off level: the level is not executed
        scale = 0.0

    pool = np.ones(len(a), dtype=bool) if candidates is None else candidates
    if not pool.any():
        return scale, -1
    s_pool = s_max[pool]
    critical = int(np.flatnonzero(pool)[np.argmax(s_pool <= np.min(s_pool) + SCALE_ATOL)])  # first of the tie
    return scale, critical


def followed_scales(task: Task, qdd_prev: np.ndarray, JP: Pseudoinverse):
    """The scales ``s`` at which the commands of eq. (9) follow the task, ``J_k qdd + drift_k =
    s xdd_k`` (eq. 1), as an interval ``(lo, hi)``; None when no ``s > 0`` does (the level is
    not executed). The direction rule of :mod:`.reference`; ``JP`` is :func:`~sns_vs_qp.linalg.pinv_rank`
    of ``J_k P_{k-1}`` and ``qdd_prev`` the command ``qdd_{k-1}`` of the levels above.

    A command of eq. (9) at scale s misses the scaled task by ``e(s) = z - s y``: ``y`` the part
    of ``xdd_k`` outside ``range(J_k P_{k-1})`` (what no command in the null space of the levels
    above reaches; the saturations of Algorithm 3 keep that range), ``z`` that part of
    ``drift_k + J_k qdd_{k-1}``. Both vanish when ``J_k P_{k-1}`` keeps its ``m_k`` rows. The
    budget for ``|e(s)|`` is ``DIRECTION_RTOL (1 + |xdd_k|)``. What the levels below change of
    ``J_k qdd`` (through the singular values the rank rule drops, and the round-off of
    ``P_k``) is known only once they are solved: :func:`keeps_levels` holds it, refusing a
    lower level's step rather than this level.

    - ``|y|`` within half the budget (every part of ``xdd_k`` is reached): every ``s`` when
      ``|z|`` is within the other half, else None;
    - ``|y|`` beyond it but within the rank rule's ``SNS_RANK_RTOL (1 + |xdd_k|)``: None (a part
      neither reached nor known well enough to find where it cancels);
    - else only the scales near ``s_c = y.z / |y|^2``, where the parts cancel, follow:
      ``s_c -+ budget / (2 |y|)`` when the miss ``|z - s_c y|`` is within half the budget and the
      interval does not reach 0, else None (a task the level cannot move, ``J_k P_{k-1} = 0``
      without drift, has ``s_c = 0``).
    """
    xdd_norm = float(np.linalg.norm(task.xdd))
    budget = DIRECTION_RTOL * (1.0 + xdd_norm)
    if JP.rank == task.m:
        return -np.inf, np.inf
    U = JP.range_basis
    y = task.xdd - U @ (U.T @ task.xdd)
    reached = task.drift + task.J @ qdd_prev
    z = reached - U @ (U.T @ reached)
    y_norm = float(np.linalg.norm(y))
    if y_norm <= budget / 2:
        return (-np.inf, np.inf) if np.linalg.norm(z) <= budget / 2 else None
    if y_norm <= SNS_RANK_RTOL * (1.0 + xdd_norm):
        return None
    s_c = float(y @ z) / y_norm**2
    width = budget / (2 * y_norm)
    if s_c <= width or np.linalg.norm(z - s_c * y) > budget / 2:
        return None
    return s_c - width, s_c + width


def keeps_levels(tasks: Sequence[Task], scales: np.ndarray, qdd: np.ndarray, k: int) -> bool:
    """The priority guard: whether the command ``qdd`` of level k (at scale ``scales[k] > 0``)
    keeps every executed task level ``j <= k``, ``|J_j qdd + drift_j - s_j xdd_j| + eps m_j n
    |J_j|_F |qdd| <= PRIORITY_RTOL (1 + |xdd_j|)`` (eq. 1; the second term is the round-off of
    evaluating ``J_j qdd``). A level whose command does not is not executed (scale 0, the
    command of the levels above stays): its step would change a level above by more than the
    accuracy the family promises, through what eq. (3) computed in floating point leaves of
    that level in its null space (``eps |J_j|`` times the step, which matters when the step
    dwarfs ``|xdd_j|``). Configuration-space levels (eq. 11) are held by Algorithm 4 itself
    and are not checked.
    """
    qdd_norm = float(np.linalg.norm(qdd))
    for j in range(k + 1):
        task = tasks[j]
        if scales[j] <= 0.0 or task.is_configuration_space:
            continue
        miss = float(np.linalg.norm(task.J @ qdd + task.drift - scales[j] * task.xdd))
        round_off = EPS * task.J.size * float(np.linalg.norm(task.J)) * qdd_norm
        if miss + round_off > PRIORITY_RTOL * (1.0 + float(np.linalg.norm(task.xdd))):
            return False
    return True
