"""The metrics of docs/design.md, defined once, on the command actually applied."""

from __future__ import annotations

import numpy as np

from .problem import Problem, Task
from .tolerances import AGREE_TOL


def achieved(task: Task, qdd: np.ndarray) -> np.ndarray:
    """Achieved task acceleration ``J_k qdd + drift_k`` (eq. 1)."""
    return task.J @ qdd + task.drift


def task_error(task: Task, qdd: np.ndarray) -> float:
    """``|J_k qdd + drift_k - xdd_k|`` (2-norm)."""
    return float(np.linalg.norm(achieved(task, qdd) - task.xdd))


def scaled_residual(task: Task, qdd: np.ndarray, scale: float) -> float:
    """``|J_k qdd + drift_k - s_k xdd_k|``: zero when the level is executed exactly at its scale."""
    return float(np.linalg.norm(achieved(task, qdd) - scale * task.xdd))


def angle(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Angle [rad] between ``x`` and ``y`` along their last axis, NaN where either is zero.

    ``2 atan2(|u - v|, |u + v|)`` of the unit vectors ``u``, ``v`` (Kahan's formula): round-off
    moves it by a few ulps at every angle, where ``arccos(u . v)`` turns the round-off of a
    cosine near 1 into an angle of its square root (1.5e-8 rad for an angle of 0).
    """
    nx = np.linalg.norm(x, axis=-1, keepdims=True)
    ny = np.linalg.norm(y, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        u, v = x / nx, y / ny
        value = 2.0 * np.arctan2(np.linalg.norm(u - v, axis=-1), np.linalg.norm(u + v, axis=-1))
    return np.where((nx[..., 0] > 0.0) & (ny[..., 0] > 0.0), value, np.nan)


def direction_error(task: Task, qdd: np.ndarray) -> float:
    """:func:`angle` between achieved and desired task acceleration; 0 when either is zero."""
    value = float(angle(achieved(task, qdd), task.xdd))
    return 0.0 if np.isnan(value) else value


def bound_violation(problem: Problem, qdd: np.ndarray) -> float:
    """``max(0, lower - qdd, qdd - upper)`` in the infinity norm and, for a problem with rows,
    the largest ``(G_i qdd - h_i) / (1 + |h_i|)``."""
    box = float(max(0.0, np.max(problem.lower - qdd), np.max(qdd - problem.upper)))
    if problem.G is None or problem.h is None:
        return box
    return max(box, float(np.max((problem.G @ qdd - problem.h) / (1.0 + np.abs(problem.h)))))


def two_sided_row_use(problem: Problem, qdd: np.ndarray) -> float:
    """How far the command goes into rows that come in pairs, ``lo <= A qdd <= hi``: 0 at
    the middle of every pair, 1 on a bound.

    The rows are paired when ``G = [A; -A]`` exactly, with ``hi = h[:r]``, ``lo = -h[r:]``
    (``r`` = rows / 2) and ``hi > lo``; then

    .. math:: \\max_i \\frac{|A_i \\ddot q - (hi_i + lo_i)/2|}{(hi_i - lo_i)/2},

    on the torque rows of Sect. IV-A (``A = M``, ``hi = T_max - n``, ``lo = -T_max - n``) the
    largest ``|tau_i| / T_max,i`` of ``tau = M qdd + n``.

    Parameters
    ----------
    problem : Problem
        The problem whose rows ``G qdd <= h`` are measured.
    qdd : (n,) ndarray
        The applied command.

    Returns
    -------
    float
        The largest use of a pair; NaN without rows, for rows that are not paired, and for a
        NaN command.
    """
    G, h = problem.G, problem.h
    if G is None or h is None or len(G) == 0 or len(G) % 2:
        return float("nan")
    r = len(G) // 2
    A, hi, lo = G[:r], h[:r], -h[r:]
    if not np.array_equal(G[r:], -A) or not np.all(hi > lo):
        return float("nan")
    return float(np.max(np.abs(A @ qdd - 0.5 * (hi + lo)) / (0.5 * (hi - lo))))


def task_errors(problem: Problem, qdd: np.ndarray) -> np.ndarray:
    """:func:`task_error` of every level."""
    return np.array([task_error(t, qdd) for t in problem.tasks])


def agrees(value: float, reference: float, size: float = 0.0) -> bool:
    """``|value - reference| <= AGREE_TOL (1 + size)``: the same answer for the metrics."""
    return abs(value - reference) <= AGREE_TOL * (1.0 + size)


def lexicographic_gap(scales: np.ndarray, reference_scales: np.ndarray) -> tuple[float, int]:
    """``scale_gap`` decided lexicographically: the first level whose scale differs from
    the reference's (beyond ``AGREE_TOL``) decides.

    Returns ``(gap, level)``: ``gap = scale_k - scale_k(reference)`` at that level
    (negative: the method is worse than the reference; positive: better, which would
    mean the reference is wrong), or ``(0.0, -1)`` when every level agrees.
    """
    for k, (s, r) in enumerate(zip(scales, reference_scales)):
        if not agrees(s, r):
            return float(s - r), k
    return 0.0, -1


def priority_kept(error_full: float, error_alone: float, size: float) -> bool:
    """``priority_kept_k``: the levels below k did not worsen level k's task error
    (``error_full <= error_alone + AGREE_TOL (1 + size)``), where ``error_alone`` is the
    error of the same method on the stack cut after level k."""
    return error_full <= error_alone + AGREE_TOL * (1.0 + size)
