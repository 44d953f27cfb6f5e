"""The QP of one level of a hierarchy, over ``(u, v)`` (docs/qp.md, *The level loop*).

The command moves from ``x_{k-1}``, the command after the levels above, only in the null
space of their Jacobians, ``x = x_{k-1} + Z u``, ``Z`` an orthonormal basis of it (frozen.py);
``v`` are the level's own variables (the cascade's ``sigma``, the least-squares slack ``w``)::

    J_k Z u + E_k v = rhs_k - J_k x_{k-1}                   the level's task (eq. 1), unit size
    lower - x_{k-1} <= Z u <= upper - x_{k-1}               the box (eq. 7), unit size
    G Z u <= h - G x_{k-1}                                  the problem's rows, unit size
    |u_j| <= sum_i |Z_ij| (upper_i - lower_i)               implied by the box: every variable bounded

At the first level ``Z = I`` and the box is simple bounds on ``u``; below it, the box rows
and the problem's rows are widened by QP_BOX_MARGIN (:func:`_rows`), and a joint or row the
null space does not move (``RANK_RTOL``) has no row. The levels above are kept by
construction, to round-off. The rows are presolved (presolve.py).
"""

from __future__ import annotations

import functools

import numpy as np

from ...tolerances import QP_BOX_MARGIN, RANK_RTOL
from .backends import LevelQP
from .frozen import Frozen
from .presolve import independent_equalities
from .unit_size import Level


@functools.lru_cache(maxsize=64)  # made once per size and weight, not at each level
def _hessian(d: int, weight: float, nv: int, P_v: bytes) -> np.ndarray:
    """``diag(weight I_d, P_v)``, the Hessian of :func:`level_qp`, ``P_v`` (nv, nv) as its
    bytes (a template, copied at each use)."""
    P = np.zeros((d + nv, d + nv))
    P[:d, :d] = weight * np.eye(d)
    P[d:, d:] = np.frombuffer(P_v).reshape(nv, nv)
    return P


def level_qp(level: Level, frozen: Frozen, rhs: np.ndarray, weight: float, E: np.ndarray, P_v: np.ndarray,
             q_v: np.ndarray, v_lower: np.ndarray, v_upper: np.ndarray) -> LevelQP:
    """The QP of one level over ``(u, v)`` (module docstring): the rows
    ``J x + E v = rhs``, cost ``weight/2 |x_{k-1} + Z u|^2 + 1/2 v^T P_v v + q_v^T v``
    (constant dropped)."""
    unit, Z, d, nv = frozen.unit, frozen.Z, frozen.dimension, len(q_v)
    P = _hessian(d, weight, nv, P_v.tobytes()).copy()
    x = frozen.x
    b = rhs - level.J.dot(x)
    C = c_lower = c_upper = None
    if Z is None:
        q = np.concatenate((weight * x, q_v))
        A = np.concatenate((level.J, E), axis=1)
        lb = np.concatenate((unit.lower - x, v_lower))
        ub = np.concatenate((unit.upper - x, v_upper))
    else:
        JZ, ZT_x = (level.J.dot(Z), Z.T.dot(x)) if frozen.contiguous else (level.J @ Z, Z.T @ x)
        q = np.concatenate((weight * ZT_x, q_v))
        A = np.concatenate((JZ, E), axis=1)
        moves = frozen.moves
        if moves is None:  # every joint moves, the usual case
            C = np.concatenate((Z, np.zeros((len(Z), nv))), axis=1)
            c_lower = unit.lower - x - QP_BOX_MARGIN
            c_upper = unit.upper - x + QP_BOX_MARGIN
        elif any(moves.tolist()):
            C = np.concatenate((Z[moves], np.zeros((int(np.count_nonzero(moves)), nv))), axis=1)
            x_moves = x[moves]
            c_lower = unit.lower[moves] - x_moves - QP_BOX_MARGIN
            c_upper = unit.upper[moves] - x_moves + QP_BOX_MARGIN
        reach = (unit.upper - unit.lower).dot(np.abs(Z))
        lb = np.concatenate((-reach, v_lower))
        ub = np.concatenate((reach, v_upper))
    G = h = None
    if unit.G is not None:
        assert unit.h is not None  # given with G (UnitProblem)
        G, h = _rows(unit.G, unit.h, Z, x, nv, None if Z is None else reach)
    return independent_equalities(LevelQP(P=P, q=q, A=A, b=b, C=C, c_lower=c_lower, c_upper=c_upper, lb=lb, ub=ub,
                                          G=G, h=h))


def _rows(G: np.ndarray, h: np.ndarray, Z: np.ndarray | None, x: np.ndarray, nv: int,
          reach: np.ndarray | None) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The problem's rows over ``(u, v)``, ``G Z u <= h - G x`` (module docstring). Below the
    first level (``Z`` given) a row that the bounds ``|u_j| <= reach_j`` imply or that the
    null space does not move is left out (proxqp stalls on such rows), and a side is at
    least 0 (a row that ``x`` misses by the accuracy of the levels above is held where it
    is), widened by QP_BOX_MARGIN; None when no row is left."""
    slack = h - G @ x
    if Z is not None:
        assert reach is not None  # given with Z
        G = G @ Z
        size = np.abs(G)
        kept = (size @ reach > slack) & (size.max(axis=1, initial=0.0) > RANK_RTOL)
        if not kept.any():
            return None, None
        G, slack = G[kept], np.maximum(slack[kept], 0.0) + QP_BOX_MARGIN
    return np.concatenate((G, np.zeros((len(G), nv))), axis=1), slack

