"""``qp-lexls``: the classic hierarchical least squares, level by level on a QP backend.

Level k, in the unit size and the null space of the levels above (unit_size.py, level_qp.py),
variables ``(u, w_k)``, the slack ``w_k`` being the task error of eq. (1) in unit size::

    minimize    1/2 (|w_k|^2 + LEXLS_REGULARIZATION |x|^2),   x = x_{k-1} + Z u
    subject to  J_k x - w_k = r_k           i.e. w_k = (J_k qdd + drift_k - xdd_k) / c_k
                the box (eq. 7)

Unlike the cascade, the direction of ``xdd_k`` is not kept: a level that cannot be met is
met as closely as the box and the levels above allow, in the least-squares sense. The
regularisation makes each QP strictly convex and, on the last level, picks the smallest
command among the least-squares ones. Levels are frozen as in level_loop.py;
``Solution.scales`` are the executed scales (answer.fitted_scale), the status ``optimal``
only when every task is met to ``QP_ACCURACY`` (answer.least_squares_answer).
"""

from __future__ import annotations

import numpy as np

from ...problem import Problem
from ...solution import Solution
from ...tolerances import LEXLS_REGULARIZATION, QP_ACCURACY, QP_TIME_LIMIT
from ..registry import register
from .backends import installed_backends
from .one_qp_per_level import LevelForm, solve_one_qp_per_level
from .unit_size import Level


def _build(level: Level):
    m = len(level.xdd)
    bound = np.full(m, np.inf)
    return level.xdd + level.g, LEXLS_REGULARIZATION, -np.eye(m), np.eye(m), np.zeros(m), -bound, bound


#: The least-squares level: slack ``w = J x - xdd - g``, the task error in unit size.
LEXLS_FORM = LevelForm(build=_build, guess=lambda level, x, scale: level.J @ x - level.xdd - level.g)


@register("qp-lexls", aim="least-squares", keeps_box=True, accuracy=QP_ACCURACY, prepare=installed_backends,
          takes_rows=True)
def solve_qp_lexls(
    problem: Problem,
    backend: str = "quadprog",
    time_limit: float = QP_TIME_LIMIT,
    warm_start: Solution | None = None,
) -> Solution:
    """Hierarchical least squares (module docstring); the options are those of ``qp-cascade``.

    Parameters
    ----------
    backend : one of :data:`~sns_vs_qp.methods.qp.backends.table.BACKENDS` (qpsolvers name); by
        default quadprog, an exact active set (bounded, deterministic, and the answers of
        ``daqp-hier`` level by level, which proxqp's are not always).
    time_limit : seconds per backend solve, passed to the backends that have a time limit;
        a solve stopped there is a ``timeout`` level.
    warm_start : a previous :class:`~sns_vs_qp.solution.Solution` of a problem of the same shape.
    """
    return solve_one_qp_per_level(problem, LEXLS_FORM, backend, time_limit, warm_start, f"qp-lexls[{backend}]",
                                  least_squares=True)
