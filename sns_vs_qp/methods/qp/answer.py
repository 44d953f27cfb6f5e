"""The answer of a QP hierarchy: the scales its command executes and its status."""

from __future__ import annotations

import math
import operator

import numpy as np

from ...problem import Problem, Task
from ...solution import Status, status_from_floats
from ...tolerances import AGREE_TOL, QP_ACCURACY


def fitted_scale(task: Task, qdd: np.ndarray, achieved: np.ndarray | None = None) -> float:
    """The scale the command executes: ``s = <J qdd + drift, xdd> / |xdd|^2`` clipped to
    [0, 1], the component of the achieved task acceleration along the desired one (eq. 1);
    1 when ``xdd = 0``. Exact for the cascade, whose command keeps the direction.
    ``achieved``, ``J qdd + drift``, is computed when not given."""
    achieved = task.J.dot(qdd) + task.drift if achieved is None else achieved
    return _fitted(achieved.tolist(), task.xdd.tolist())


def _fitted(achieved: list, xdd: list) -> float:
    """:func:`fitted_scale` of Python floats."""
    # Python floats: fewer numpy calls on these small arrays (docs/speed.md, *The QP methods' whole call*)
    norm2 = sum(map(operator.mul, xdd, xdd))
    if norm2 == 0.0:
        return 1.0
    return min(max(sum(map(operator.mul, achieved, xdd)) / norm2, 0.0), 1.0)


#: The statuses of a level that gave no answer, in the order :func:`_unanswered` looks for them.
_UNANSWERED = (Status.TIMEOUT, Status.FAILED)


def _unanswered(level_statuses: list[str]) -> Status | None:
    """The hierarchy's status when a level gave no answer: ``timeout`` when one timed out,
    else ``failed`` when one failed; None when every level answered."""
    for status in _UNANSWERED:
        if status in level_statuses:
            return status
    return None


def least_squares_answer(problem: Problem, qdd: np.ndarray, solved: list[bool],
                         level_statuses: list[str]) -> tuple[np.ndarray, Status]:
    """The scales (:func:`fitted_scale`, 0 for a level not ``solved``) and the status of a
    least-squares answer: ``timeout`` or ``failed`` when a level was; ``optimal`` only when
    every task error is within ``QP_ACCURACY (1 + |xdd_k|)`` (every task met, to the
    methods' accuracy); else ``infeasible`` when no scale is positive, ``scaled`` otherwise."""
    fitted, met = [], True
    # Python floats: fewer numpy calls on these small arrays (docs/speed.md, *The QP methods' whole call*)
    for task, ok in zip(problem.tasks, solved):
        achieved, xdd = (task.J.dot(qdd) + task.drift).tolist(), task.xdd.tolist()
        fitted.append(_fitted(achieved, xdd) if ok else 0.0)
        if met:
            met = math.dist(achieved, xdd) <= QP_ACCURACY * (1.0 + math.hypot(*xdd))
    scales = np.array(fitted)
    if (unanswered := _unanswered(level_statuses)) is not None:
        return scales, unanswered
    if met:
        return scales, Status.OPTIMAL
    return scales, Status.INFEASIBLE if not any(map((0.0).__lt__, fitted)) else Status.SCALED


def snapped_status(scales: list[float], level_statuses: list[str]) -> Status:
    """``timeout`` or ``failed`` when a level was, else the status of the scales (Python
    floats), a scale within ``AGREE_TOL`` of 1 counting as 1 (a QP answers to its accuracy;
    the scales themselves are reported as solved)."""
    if (unanswered := _unanswered(level_statuses)) is not None:
        return unanswered
    return status_from_floats([1.0 if s >= 1.0 - AGREE_TOL else s for s in scales])

