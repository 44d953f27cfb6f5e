"""``qp-lexls``: the classic hierarchical least squares, level by level on a QP backend.

Level k, variables ``(qdd, w_k)``, the slack ``w_k`` being the task error of eq. (1):

    minimize    1/2 (|w_k|^2 + LEXLS_REGULARIZATION |qdd|^2)
    subject to  J_k qdd - w_k = xdd_k - drift_k
                J_i qdd = xdd_i - drift_i + w_i*     every i < k, frozen at its optimal slack
                lower <= qdd <= upper                the box (eq. 7)

Unlike the cascade, the direction of ``xdd_k`` is not kept: a level that cannot be met is
met as closely as the box and the levels above allow, in the least-squares sense. The
regularisation makes each QP strictly convex and, on the last level, picks the smallest
command among the least-squares ones. The levels are frozen at what they achieve,
``J_i qdd_i``, exactly or within the two-sided inequality of hierarchy.py, and share the
cascade's level loop, backends, time limit and warm start. ``Solution.scales`` are the
executed scales of :func:`~sns_vs_qp.methods.qp.hierarchy.fitted_scale` (the component of
the achieved task acceleration along the desired one).
"""

from __future__ import annotations

import numpy as np

from ...problem import Problem, Task
from ...solution import Solution
from ...tolerances import LEXLS_REGULARIZATION, QP_ACCURACY, QP_FREEZE_WIDTH, QP_TIME_LIMIT
from ..registry import register
from .backends import installed_backends
from .hierarchy import Freezing, LevelForm, extended_bounds, solve_one_qp_per_level


def _build(problem: Problem, task: Task):
    n, m = problem.n, task.m
    P = np.diag(np.concatenate([np.full(n, LEXLS_REGULARIZATION), np.ones(m)]))
    return -np.eye(m), extended_bounds(problem, np.full(m, -np.inf), np.full(m, np.inf)), P, np.zeros(n + m)


#: The least-squares level: slack ``w = J qdd + drift - xdd``, frozen at ``J qdd``.
LEXLS_FORM = LevelForm(
    build=_build,
    target=lambda task, x: task.J @ x[: task.J.shape[1]],
    guess=lambda task, qdd, scale: np.concatenate([qdd, task.J @ qdd + task.drift - task.xdd]),
)


@register("qp-lexls", aim="least-squares", keeps_box=True, accuracy=QP_ACCURACY, prepare=installed_backends)
def solve_qp_lexls(
    problem: Problem,
    backend: str = "quadprog",
    freeze: str = "equality",
    freeze_width: float = QP_FREEZE_WIDTH,
    time_limit: float = QP_TIME_LIMIT,
    warm_start: Solution | None = None,
) -> Solution:
    """Hierarchical least squares (module docstring); the options are those of ``qp-cascade``.

    Parameters
    ----------
    backend : one of :data:`~sns_vs_qp.methods.qp.backends.BACKENDS` (qpsolvers name); by
        default quadprog, an exact active set (bounded, deterministic, and the answers of
        ``daqp-hier`` level by level, which proxqp's are not always).
    freeze : ``"equality"`` or ``"inequality"`` (two-sided, relative half-width ``freeze_width``).
    time_limit : seconds per backend solve, passed to the backends that have a time limit;
        a solve stopped there is a ``timeout`` level.
    warm_start : a previous :class:`Solution` of a problem of the same shape.
    """
    return solve_one_qp_per_level(
        problem, LEXLS_FORM, backend, Freezing(freeze, freeze_width), time_limit, warm_start, f"qp-lexls[{backend}]",
    )
