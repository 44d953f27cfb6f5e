"""``qp-weighted``: one weighted QP, the formulation of TSID, pink and mink (docs/methods.md).

Every level a weighted least-squares term, the box (eq. 7) as hard bounds, priority only as
weight ratios. In unit size (unit_size.py: ``x`` the free joints in units of ``B``, each
level's rows divided by their size ``c_k``), variables ``(x, w)``::

    minimize    1/2 (|w|^2 + damping |x|^2)
    subject to  sqrt(W_k) (J_k x - b_k) = w_k       W_k the weights normalised to largest 1
                J_1 x = b_1                          with ``hard_first`` (level 1 not weighted)
                the box (eq. 7), the problem's rows G qdd <= h

so that ``|w|^2 = sum_k W_k |J_k qdd + drift_k - xdd_k|^2 / c_k^2``. The Hessian is
``diag(damping I, I)`` whatever the tasks' conditioning (that of ``qp-lexls``).
``Solution.scales`` and the status are those of answer.least_squares_answer.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np

from ...errors import MethodError
from ...problem import Problem
from ...solution import NO_COMMAND, Solution, Status
from ...tolerances import QP_ACCURACY, QP_TIME_LIMIT, WEIGHTED_DAMPING
from ..registry import register
from .answer import least_squares_answer
from .backends import Backend, LevelQP, check_backend, check_time_limit, installed_backends, solve_level_qp
from .certificates import proved_infeasible
from .level_loop import previous_solution
from .presolve import independent_equalities
from .unit_size import UnitProblem, nearest_to_zero

#: The default ``ratio``: TSID's and pink's examples weigh a posture task 1e-3 of the main task.
DEFAULT_RATIO = 1e3


def checked_options(problem: Problem, backend: str, ratio: float, weights: Sequence[float] | None,
                    damping: float, time_limit: float) -> tuple[Backend, np.ndarray]:
    """The options of a weighted QP, checked (MethodError naming the option): the backend's row
    and the weights of :func:`level_weights`."""
    spec = check_backend(backend)
    check_time_limit(time_limit)
    if not damping > 0.0:
        raise MethodError(f"damping: must be > 0 (a unique answer), got {damping}")
    return spec, level_weights(problem.levels, ratio, weights)


def level_weights(levels: int, ratio: float, weights: Sequence[float] | None) -> np.ndarray:
    """The weight of each level, normalised to largest 1: ``weights`` when given (one per
    level, each > 0), else ``w_k = ratio^-(k-1)`` (``ratio >= 1``: level 1 heaviest).

    Parameters
    ----------
    levels : the number of levels of the problem.
    ratio : the ratio of the weights of two consecutive levels.
    weights : explicit weights, or None.

    Returns
    -------
    numpy.ndarray
        (levels,) the weights divided by the largest; MethodError naming the option when
        ``weights`` or ``ratio`` is wrong.
    """
    if weights is None:
        if not ratio >= 1.0:
            raise MethodError(f"ratio: must be >= 1 (level 1 heaviest), got {ratio}")
        return ratio ** -np.arange(levels, dtype=float)
    if isinstance(weights, str) or not isinstance(weights, Sequence | np.ndarray) or (
            isinstance(weights, np.ndarray) and weights.ndim != 1):
        raise MethodError(f"weights: expected one number per level, got {type(weights).__name__}")
    values = list(weights)  # the numbers themselves are checked below (a nested list fails there)
    if len(values) != levels:
        raise MethodError(f"weights: expected {levels} (one per level), got {len(values)}")
    if not all(isinstance(w, int | float) and not isinstance(w, bool) and math.isfinite(w) and w > 0.0
               for w in values):
        raise MethodError(f"weights: each must be a finite number > 0, got {values}")
    w = np.array(values, dtype=float)
    return w / w.max()


def weighted_qp(unit: UnitProblem, weights: np.ndarray, damping: float, hard_first: bool,
                x_guess: np.ndarray | None = None) -> tuple[LevelQP, np.ndarray | None]:
    """The QP of the module docstring over ``(x, w)``, ``weights`` normalised again over the
    weighted levels (levels 2 to l with ``hard_first``), and the warm start ``(x, w)`` of a
    unit-size command ``x_guess`` (None without one)."""
    d = unit.size
    rows = [unit.least_squares_rows(task) for task in unit.problem.tasks]
    hard, soft = (rows[:1], rows[1:]) if hard_first else ([], rows)
    W = weights[1:] if hard_first else weights
    roots = np.sqrt(W / W.max()) if len(W) else W
    m = sum(len(b) for _, b in soft)
    A_hard = [np.concatenate((J, np.zeros((len(J), m))), axis=1) for J, _ in hard]
    A_soft = np.concatenate((np.concatenate([r * J for r, (J, _) in zip(roots, soft)]), -np.eye(m)), axis=1) \
        if m else np.zeros((0, d))
    A = np.concatenate(A_hard + [A_soft])
    b = np.concatenate([b for _, b in hard] + [r * b for r, (_, b) in zip(roots, soft)])
    P = np.diag(np.concatenate((np.full(d, damping), np.ones(m))))
    free = np.full(m, np.inf)
    G = None if unit.G is None else np.concatenate((unit.G, np.zeros((len(unit.G), m))), axis=1)
    qp = LevelQP(P=P, q=np.zeros(d + m), A=A, b=b, C=None, c_lower=None, c_upper=None,
                 lb=np.concatenate((unit.lower, -free)), ub=np.concatenate((unit.upper, free)), G=G, h=unit.h)
    guess = None
    if x_guess is not None:
        guess = np.concatenate([x_guess] + [r * (J @ x_guess - b) for r, (J, b) in zip(roots, soft)])
    return independent_equalities(qp), guess


@register("qp-weighted", aim="none", keeps_box=True, accuracy=QP_ACCURACY, prepare=installed_backends,
          takes_rows=True)
def solve_qp_weighted(
    problem: Problem,
    backend: str = "quadprog",
    ratio: float = DEFAULT_RATIO,
    weights: Sequence[float] | None = None,
    damping: float = WEIGHTED_DAMPING,
    hard_first: bool = False,
    time_limit: float = QP_TIME_LIMIT,
    warm_start: Solution | None = None,
) -> Solution:
    r"""One weighted QP over every level (module docstring): it keeps the box, not priority.

    .. math::

        \min_{lower \le \ddot q \le upper} \sum_k W_k \frac{|J_k \ddot q + \dot J_k \dot q
        - \ddot x_k|^2}{c_k^2} + damping \frac{|\ddot q|^2}{B^2}

    (eq. 1 as a cost, eq. 7 as bounds). ``scales`` are the fitted scales of the command
    (answer.fitted_scale); status ``optimal`` only when every task is met to QP_ACCURACY.

    Parameters
    ----------
    backend : one of :data:`~sns_vs_qp.methods.qp.backends.table.BACKENDS`; by default quadprog, an
        exact active set, which resolves the small weights of the lower levels to round-off.
    ratio : ``w_k = ratio^-(k-1)``, at least 1; default :data:`DEFAULT_RATIO`.
    weights : one weight per level, each > 0, instead of ``ratio``; normalised to largest 1.
    damping : > 0, the weight of ``|x|^2`` in unit size, so that the answer is unique; default
        ``WEIGHTED_DAMPING`` (1e-6): a level weighted below it is outweighed by it.
    hard_first : level 1 as the equality ``J_1 qdd + drift_1 = xdd_1`` (TSID's level 0, pink's
        constraints), the others weighted. When no command of the box meets it, the answer is
        ``infeasible`` at the point of the box nearest to 0, every scale 0.
    time_limit : seconds of the backend solve, for the backends that have a time limit.
    warm_start : a previous :class:`~sns_vs_qp.solution.Solution` of a problem of the same shape.
    """
    spec, W = checked_options(problem, backend, ratio, weights, damping, time_limit)
    previous = previous_solution(problem, warm_start)
    start = time.perf_counter()
    unit = UnitProblem(problem)
    x_previous = None if previous is None or not spec.warm_start else unit.unit(previous.qdd)
    qp, guess = weighted_qp(unit, W, damping, hard_first, x_previous)
    built = time.perf_counter() - start
    result = solve_level_qp(qp, backend, time_limit, guess)
    if result.status in NO_COMMAND and proved_infeasible(qp, result):
        result.status = "infeasible"
    x = nearest_to_zero(unit) if result.x is None else unit.into_box(result.x[: unit.size])[0]
    qdd = unit.command(x)
    solved = result.status == "optimal"
    scales, status = least_squares_answer(problem, qdd, [solved] * problem.levels, [result.status])
    if result.status == "infeasible":
        status = Status.INFEASIBLE
    return Solution(
        qdd=qdd,
        scales=scales,
        status=status,
        method=f"qp-weighted[{backend}]",
        solve_time=result.solve_time,
        extras={"backend": backend, "weights": W.tolist(), "damping": damping, "hard_first": hard_first,
                "raw_status": result.raw_status, "polished": result.polished,
                "build_time": built + result.build_time, "warm_start": guess is not None,
                "fixed_joints": unit.fixed_joints},
    )

