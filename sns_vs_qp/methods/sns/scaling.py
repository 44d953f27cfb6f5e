"""Algorithm 2: the task scaling factor at the acceleration level."""

from __future__ import annotations

import numpy as np

from ...tolerances import SCALE_ATOL, box_slack


def task_scaling_factor(
    a: np.ndarray,
    b: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    candidates: np.ndarray | None = None,
) -> tuple[float, int]:
    """Algorithm 2 (getTaskScalingFactor): the largest ``s`` in [0, 1] with
    ``lower <= b + s a <= upper``, and the most critical joint.

    For each joint ``S_min,i = (Qdd_min,i - b_i)/a_i`` and ``S_max,i = (Qdd_max,i - b_i)/a_i``
    (swapped when ``a_i < 0``); ``s_max = min_i S_max,i``, ``s_min = max_i S_min,i``; the
    scale is 0 when ``s_min > s_max``, ``s_max < 0`` or ``s_min > 1``, else ``min(s_max, 1)``.

    A component ``a_i`` that is zero (``SCALE_ATOL``) sets no limit when ``b_i`` is inside
    its bounds and makes the level infeasible (scale 0, ``S_max,i = -inf``) when it is not:
    no division by zero, no NaN. A ``b_i`` within the box tolerance of a bound
    (:func:`~sns_vs_qp.tolerances.box_slack`) is read as at the bound, so that a joint
    saturated by a previous step does not read as a violation. A scale at or below
    ``SCALE_ATOL`` is round-off and returned as 0.

    Two more decisions are kept from round-off. ``S_min,i`` is taken on the box widened by
    its tolerance, so that a single feasible scale (``s_min = s_max``, as below a level
    that left one command) is not lost to the last bit. ``S_max,i`` within ``SCALE_ATOL``
    of the smallest are a tie, and the most critical joint is the first candidate of the tie
    (joints left at their bounds by the levels above tie at the scale where the line meets
    the command of those levels).

    Parameters
    ----------
    a, b : the command is ``b + s a``.
    lower, upper : the box of eq. (7).
    candidates : joints that may be returned as the most critical one (Algorithm 3 passes
        the enabled joints that exceed their bounds); all joints when None.

    Returns
    -------
    scale : the task scaling factor in [0, 1].
    critical : index of the first candidate whose ``S_max,i`` ties with the smallest, or -1
        when there is no candidate.
    """
    lower_slack, upper_slack = box_slack(lower), box_slack(upper)
    inside = (b >= lower - lower_slack) & (b <= upper + upper_slack)
    at_lower, at_upper = np.abs(b - lower) <= lower_slack, np.abs(b - upper) <= upper_slack
    b = np.where(at_lower, lower, np.where(at_upper, upper, b))  # at the bound within tolerance
    zero = np.abs(a) <= SCALE_ATOL * (1.0 + np.max(np.abs(a), initial=0.0))
    safe_a = np.where(zero, 1.0, a)
    s_min = np.where(a < 0, upper + upper_slack - b, lower - lower_slack - b) / safe_a  # widened box
    s_max = np.where(a < 0, lower - b, upper - b) / safe_a
    s_min = np.where(zero, np.where(inside, -np.inf, np.inf), s_min)
    s_max = np.where(zero, np.where(inside, np.inf, -np.inf), s_max)

    smax = float(np.min(s_max))
    smin = float(np.max(s_min))
    scale = 0.0 if (smin > smax or smax < 0.0 or smin > 1.0) else min(smax, 1.0)
    if scale <= SCALE_ATOL:  # a scale at round-off level: the level is not executed
        scale = 0.0

    pool = np.ones(len(a), dtype=bool) if candidates is None else candidates
    if not pool.any():
        return scale, -1
    s_pool = s_max[pool]
    critical = int(np.flatnonzero(pool)[np.argmax(s_pool <= np.min(s_pool) + SCALE_ATOL)])  # first of the tie
    return scale, critical
