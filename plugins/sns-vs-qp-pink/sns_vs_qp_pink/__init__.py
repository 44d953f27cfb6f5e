"""``pink-weighted``: qp-weighted's QP solved by pink's ``solve_ik`` (docs/methods.md).

A cross-check of ``qp-weighted`` through a library practitioners use: the same problem in unit
size (methods/qp/unit_size.py: ``x = qdd / B`` over the free joints, level ``k``'s rows
``J_k x = b_k`` divided by its size ``c_k``) as pink tasks of Jacobian ``J_k`` and error
``-b_k``, gain 1, cost ``sqrt(W_k)``, the box as pink's only limit, ``dt = 1`` and pink's
damping the damping of ``|x|^2``, so that pink's objective is

    1/2 (sum_k W_k |J_k qdd + drift_k - xdd_k|^2 / c_k^2 + damping |qdd|^2 / B^2)

(the Hessian ``damping I + sum_k W_k J_k^T J_k``, pink's ``build_ik``). The configuration is a
stand-in: a chain of prismatic joints, one per free joint, whose tangent space is that of
``x``; pink reads nothing else of it, as the tasks carry their Jacobians.
"""

from __future__ import annotations

from collections.abc import Sequence

from sns_vs_qp import Problem, Solution, register
from sns_vs_qp.methods.qp.backends import installed_backends
from sns_vs_qp.methods.qp.weighted import DEFAULT_RATIO, checked_options
from sns_vs_qp.tolerances import QP_ACCURACY, QP_TIME_LIMIT, WEIGHTED_DAMPING


def _prepare() -> None:
    """The backends and pink (:mod:`sns_vs_qp_pink.solver`), before the first solve."""
    installed_backends()
    from . import solver  # noqa: F401


@register("pink-weighted", aim="none", keeps_box=True, accuracy=QP_ACCURACY, prepare=_prepare,
          in_default_run=False)  # a cross-check of qp-weighted, which the run has
def solve_pink_weighted(
    problem: Problem,
    backend: str = "quadprog",
    ratio: float = DEFAULT_RATIO,
    weights: Sequence[float] | None = None,
    damping: float = WEIGHTED_DAMPING,
    time_limit: float = QP_TIME_LIMIT,
) -> Solution:
    r"""qp-weighted's QP (methods/qp/weighted.py) through pink's ``solve_ik`` (module docstring).

    .. math::

        \min_{lower \le \ddot q \le upper} \sum_k W_k \frac{|J_k \ddot q + \dot J_k \dot q
        - \ddot x_k|^2}{c_k^2} + damping \frac{|\ddot q|^2}{B^2}

    (eq. 1 as a cost, eq. 7 as bounds). ``scales`` and the status are qp-weighted's
    (answer.least_squares_answer); ``failed`` when pink finds no solution.

    Parameters
    ----------
    backend : pink's ``solver``, one of
        :data:`~sns_vs_qp.methods.qp.backends.table.BACKENDS`, given the accuracy options, the
        fixed options and the time limit of its row as qp-weighted gives them (but those of
        :data:`sns_vs_qp_pink.solver.NOT_TAKEN`); default quadprog.
    ratio : ``W_k = ratio^-(k-1)``, at least 1; default ``DEFAULT_RATIO`` (qp-weighted's).
    weights : one weight per level, each > 0, instead of ``ratio``; normalised to largest 1.
    damping : > 0, pink's ``damping``, the weight of ``|x|^2`` in unit size; default
        ``WEIGHTED_DAMPING`` (qp-weighted's).
    time_limit : seconds of the backend solve, for the backends that have a time limit.

    Returns
    -------
    Solution
        ``solve_time``: pink's build and solve (``extras["build_time"]``: the unit-size rows).
    """
    spec, W = checked_options(problem, backend, ratio, weights, damping, time_limit)
    from .solver import solve

    return solve(problem, spec, W, damping, time_limit)
