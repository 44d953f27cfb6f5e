"""The baselines of Sect. III: classic task priority, eqs. (2)-(3), clipped by the hardware
(``tp-clip``) or with the "standard task scaling" (``tp-scaled``)."""

from __future__ import annotations

import numpy as np

from ..linalg import load_lapack, null_space_update, pinv_rank, spectral_norm
from ..problem import Problem
from ..solution import Solution, Status, status_from_scales
from ..timing import Stopwatch
from ..tolerances import SNS_ACCURACY
from .registry import register
from .sns.scaling import followed_scales, keeps_levels, read_line, task_scaling_factor


def task_priority(problem: Problem, scale_to_box: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The recursive task-priority solution (eqs. 2-3).

    ``qdd_k = qdd_{k-1} + (J_k P_{k-1})^# (s_k xdd_k - Jdot_k qdot - J_k qdd_{k-1})`` and
    ``P_k = P_{k-1} - (J_k P_{k-1})^# J_k P_{k-1}``, with ``qdd_0 = 0``, ``P_0 = I``.

    With ``scale_to_box=False`` every ``s_k = 1`` (eqs. 2-3 as written). With
    ``scale_to_box=True`` each ``s_k`` is the largest in [0, 1] that keeps the command in
    the box left by the levels above (Algorithm 2 on ``a = (J_k P_{k-1})^# xdd_k``) among the
    scales that follow the task (the direction rule, :func:`~.sns.scaling.followed_scales`; a
    configuration-space level, eq. 11, follows it in the null space of the levels above at
    every scale), its command taken only when it keeps the levels above
    (:func:`~.sns.scaling.keeps_levels`); a level with ``s_k = 0`` is not executed (the
    command of the levels above stays; for the first level, the point of the box nearest to 0).

    Returns ``(qdd, scales, level_qdd)``, ``level_qdd[k]`` the command ``qdd_k`` after level
    k: the recursion never goes back, so it is the answer to the stack cut after k.
    """
    n = problem.n
    P = np.eye(n)
    qdd = np.zeros(n)
    scales = np.ones(problem.levels)
    level_qdd = np.empty((problem.levels, n))
    for k, task in enumerate(problem.tasks):
        JP = task.J @ P
        JP_split = pinv_rank(JP, spectral_norm(task.J))
        JP_pinv = JP_split.pinv
        a = JP_pinv @ task.xdd
        b = qdd + JP_pinv @ (-task.drift - task.J @ qdd)
        if scale_to_box:
            a, b = read_line(a, b, problem.lower, problem.upper)
            within = (-np.inf, np.inf) if task.is_configuration_space else followed_scales(
                task, qdd, JP_split)  # eq. (11): in P_{k-1} only
            scales[k] = 0.0 if within is None else task_scaling_factor(a, b, problem.lower, problem.upper,
                                                                       within=within)[0]
            if scales[k] > 0.0 and not keeps_levels(problem.tasks, scales, b + scales[k] * a, k):
                scales[k] = 0.0  # the priority guard: the step would change a level above
        if scales[k] > 0.0:
            qdd = b + scales[k] * a
        elif k == 0:
            qdd = np.clip(qdd, problem.lower, problem.upper)
        level_qdd[k] = qdd
        P = null_space_update(P, JP, JP_pinv)
    return qdd, scales, level_qdd


@register("tp-clip", aim="none", keeps_box=True, accuracy=SNS_ACCURACY, prepare=load_lapack)
def solve_tp_clip(problem: Problem) -> Solution:
    """Eqs. (2)-(3) ignoring the box, then ``clip(qdd, lower, upper)`` as the actuators do.

    ``Solution.qdd`` is the applied (clipped) command; the computed one is in
    ``extras["unclipped"]``. Every scale is 1 (nothing is scaled); the status is
    ``clipped`` when clipping changed the command. ``level_qdd[k]`` is the command after
    level k clipped, the answer to the stack cut after k.
    """
    with Stopwatch() as sw:
        computed, scales, level_computed = task_priority(problem)
        applied = np.clip(computed, problem.lower, problem.upper)
        level_qdd = np.clip(level_computed, problem.lower, problem.upper)
    clipped = bool(np.any(applied != computed))
    return Solution(
        qdd=applied,
        scales=scales,
        status=Status.CLIPPED if clipped else Status.OPTIMAL,
        method="tp-clip",
        solve_time=sw.seconds,
        level_qdd=level_qdd,
        extras={"unclipped": computed},
    )


@register("tp-scaled", aim="direction", keeps_box=True, accuracy=SNS_ACCURACY, prepare=load_lapack)
def solve_tp_scaled(problem: Problem) -> Solution:
    """Task priority (eq. 2) where each level is scaled by Algorithm 2 to fit the box left
    by the levels above it (Sect. III: s_2 = 0.5 on the 4R example)."""
    with Stopwatch() as sw:
        qdd, scales, level_qdd = task_priority(problem, scale_to_box=True)
    return Solution(
        qdd=qdd,
        scales=scales,
        status=status_from_scales(scales),
        method="tp-scaled",
        solve_time=sw.seconds,
        level_qdd=level_qdd,
    )
