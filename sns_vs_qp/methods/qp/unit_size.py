"""The problem in unit size, where its data has size 1, for the QP hierarchies (docs/qp.md).

The backends' absolute tolerances and the conditioning of every level QP are then the
same whatever the units of the problem: a joint whose box is narrower than
``QP_FIXED_WIDTH`` times the largest bound is fixed at the middle of its box and leaves
the QP; the other joints are scaled, ``x = qdd / B`` with ``B`` their largest ``|bound|``,
so that their box lies in ``[-1, 1]``; and the rows of each level are divided by their size
(largest entries of ``xdd_k`` and of ``g_k = -drift_k - J_k qdd_fixed``, the part of the task
the free joints must make; :class:`Level` for a task asked more than the box can give), at
least ``QP_ROW_FLOOR`` times the level's reach.
A problem's rows ``G qdd <= h`` become ``G[:, free] B x <= h - G qdd_fixed``, each row
divided by its size (:meth:`UnitProblem.rows`).
"""

from __future__ import annotations

import operator
from typing import NamedTuple

import numpy as np

from ...problem import Problem, Task
from ...tolerances import QP_ACCURACY, QP_FIXED_WIDTH, QP_ROW_FLOOR


class UnitProblem:
    """The problem in unit size (module docstring).

    Attributes
    ----------
    free : (n,) bool, the joints of the QP, the others fixed at ``qdd_fixed``; None when
        every joint is free (``all_free``); ``fixed_joints`` counts the others.
    B : the unit of the free joints' accelerations (their largest ``|bound|``; 1 with none).
    lower, upper : the free joints' box in units of ``B``, within ``[-1, 1]``.
    qdd_fixed : (n,) the fixed joints' command (the middle of their box), 0 elsewhere; None
        when every joint is free.
    G, h : the rows ``G x <= h`` in unit size (:meth:`rows`); None without rows.
    inner : ``(inner_lower, inner_upper)``, the inner box in unit size; None without one.
    """

    def __init__(self, problem: Problem) -> None:
        lower, upper = problem.lower, problem.upper
        # Python floats: fewer numpy calls on these small arrays (docs/speed.md, *The QP methods' whole call*)
        lows, ups = lower.tolist(), upper.tolist()
        largest = max(-min(lows), max(ups))  # max |bound|, as lower <= upper
        cut = QP_FIXED_WIDTH * largest
        self.problem = problem
        self.all_free = min(map(operator.sub, ups, lows)) > cut
        self.fixed_joints = 0
        if self.all_free:  # the usual case: B is the largest |bound| already
            self.free = None
            self.qdd_fixed = None
            self.B = largest
        else:
            fixed = (upper - lower) <= cut
            self.free = ~fixed
            self.fixed_joints = int(np.count_nonzero(fixed))
            self.qdd_fixed = np.where(fixed, 0.5 * (lower + upper), 0.0)
            lower, upper = lower[self.free], upper[self.free]
            self.B = float(np.maximum(-lower, upper).max()) if len(lower) else 1.0
        self.lower, self.upper = lower / self.B, upper / self.B
        self.G = self.h = self.inner = None
        if problem.G is not None:
            self.G, self.h = self.rows(problem)
            if problem.inner_lower is not None:
                assert problem.inner_upper is not None  # given with inner_lower (Problem)
                self.inner = (self.unit(problem.inner_lower), self.unit(problem.inner_upper))

    def rows(self, problem: Problem) -> tuple[np.ndarray | None, np.ndarray | None]:
        """``(G, h)``: the rows ``G qdd <= h`` of ``problem`` over the free joints in units of
        ``B``, ``G[:, free] B x <= h - G qdd_fixed``, each row divided by its norm, so that
        the backends' absolute tolerance is a distance in unit size (rows of small norm
        made proxqp report a feasible level infeasible); a row the box implies,
        ``sum_j max(G_ij lower_j, G_ij upper_j) <= h_i``, is left out (with every row left
        out, None: the problem is solved as one without rows)."""
        G, h = problem.G, problem.h
        assert G is not None and h is not None  # a problem with rows
        if not self.all_free:
            G, h = G[:, self.free], h - G @ self.qdd_fixed
        G = G * self.B
        cut = np.maximum(G * self.lower, G * self.upper).sum(axis=1) > h
        if not cut.any():
            return None, None
        G, h = G[cut], h[cut]
        norm = np.linalg.norm(G, axis=1)  # > 0: a row of zeros is implied
        return G / norm[:, None], h / norm

    @property
    def size(self) -> int:
        """Number of free joints."""
        return len(self.lower)

    def level(self, task: Task, least_squares: bool) -> Level:
        """Task ``task`` in unit size (module docstring), its rows divided by
        ``c = max(|xdd|, |g|, QP_ROW_FLOOR reach)`` for the least squares, whose slack is the
        task error, and by ``c = max(kappa |xdd|, |g|, QP_ROW_FLOOR reach)`` for the cascade,
        whose scale is measured in units of ``kappa`` (:class:`Level`)."""
        J, g = self._free_rows(task)
        size = max(map(abs, task.xdd.tolist()), default=0.0)
        rest = max(map(abs, g.tolist()), default=0.0)  # |g|
        reach = self.B * _largest_row_sum(J)
        kappa = 1.0
        if not least_squares and size > rest:
            kappa = 1.0 if reach + rest >= size else max((reach + rest) / size, QP_ACCURACY)
        c = max(kappa * size, rest, QP_ROW_FLOOR * reach)
        c = c if c > 0.0 else 1.0
        return Level(J=J * (self.B / c), xdd=task.xdd / c, g=g / c, kappa=kappa)

    def _free_rows(self, task: Task) -> tuple[np.ndarray, np.ndarray]:
        """``(J, g)``: ``J_k`` over the free joints and ``g = -drift_k - J_k qdd_fixed``."""
        if self.all_free:
            return task.J, -task.drift
        return task.J[:, self.free], -task.drift - task.J @ self.qdd_fixed

    def least_squares_rows(self, task: Task) -> tuple[np.ndarray, np.ndarray]:
        """``(J, b)``: the rows ``J x = b`` of ``task`` in unit size for one least-squares
        term (``daqp-hier``, ``qp-weighted``), divided by ``c = max(|xdd|, |g|)`` without the
        floor of :meth:`level`: a weighted term's row scale is its weight, and DAQP
        normalises its rows itself."""
        if self.all_free:
            c = max(max(map(abs, task.xdd.tolist())), max(map(abs, task.drift.tolist())))
            c = c if c > 0.0 else 1.0
            return task.J * (self.B / c), (task.xdd - task.drift) / c
        J, g = self._free_rows(task)
        c = max(max(map(abs, task.xdd.tolist())), max(map(abs, g.tolist())))
        c = c if c > 0.0 else 1.0
        return J * (self.B / c), task.xdd / c + g / c

    def into_box(self, x: np.ndarray) -> tuple[np.ndarray, float]:
        """``x`` projected into the box, and the size of the move (largest entry)."""
        inside = np.minimum(np.maximum(x, self.lower), self.upper)
        return inside, max(map(abs, (x - inside).tolist()), default=0.0)

    def command(self, x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """``qdd`` (n,) of a unit-size command of the free joints, written into ``out`` when given."""
        if self.qdd_fixed is None:  # all_free
            return np.multiply(x, self.B, out=out)
        if out is None:
            out = self.qdd_fixed.copy()
        else:
            out[:] = self.qdd_fixed
        out[self.free] = self.B * x
        return out

    def unit(self, qdd: np.ndarray) -> np.ndarray:
        """The unit-size command of the free joints of ``qdd`` (n,)."""
        return (qdd if self.all_free else qdd[self.free]) / self.B


def _largest_row_sum(J: np.ndarray) -> float:
    """``max_i sum_j |J_ij|`` (0 for no entry), in Python floats for a small ``J``."""
    if J.size <= 64:
        return max((sum(map(abs, row)) for row in J.tolist()), default=0.0)
    return float(np.abs(J).sum(axis=1).max()) if J.size else 0.0


class Level(NamedTuple):
    """One task in unit size: ``J x = s xdd + g`` is ``J_k qdd + drift_k = s xdd_k`` over the
    free joints, ``g = -drift_k - J_k qdd_fixed``, every side divided by the level's row
    scale (module docstring). ``kappa = min(1, max((reach + |g|) / |xdd|, QP_ACCURACY))`` (a
    smaller scale is 0 to the method's accuracy), ``reach`` the largest row sum of ``|J|``
    (how far the box can move the task; ``|s xdd| <= reach + |g|`` row by row, largest
    entries), is the unit of the cascade's scale:
    a task asked far more than the box can give (``|xdd| = 1e6`` on a box of 1) is executed
    at scales of order ``kappa``, and its QP is posed in ``s / kappa`` so that every
    variable and row has size 1 (rows at most ``1 / QP_ROW_FLOOR`` where the floor holds)."""

    J: np.ndarray
    xdd: np.ndarray
    g: np.ndarray
    kappa: float



def nearest_to_zero(unit: UnitProblem) -> np.ndarray:
    """The point of the box nearest to 0 in unit size, the command when no level is solved;
    of the inner box when the problem has one, so that it meets the rows too."""
    lower, upper = (unit.lower, unit.upper) if unit.inner is None else unit.inner
    return np.minimum(np.maximum(lower, 0.0), upper)

