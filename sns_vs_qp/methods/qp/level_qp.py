"""The QP of one level of a hierarchy, over ``(u, v)`` (docs/qp.md, *The level loop*).

The command moves from ``x_{k-1}``, the command after the levels above, only in the null
space of their Jacobians, ``x = x_{k-1} + Z u`` with ``Z`` an orthonormal basis of it
(:class:`~sns_vs_qp.methods.qp.frozen.Frozen`); ``v`` are the level's own variables (the
cascade's ``sigma``, the least-squares slack ``w``)::

    J_k Z u + E_k v = rhs_k - J_k x_{k-1}                   the level's task (eq. 1), unit size
    lower - x_{k-1} <= Z u <= upper - x_{k-1}               the box (eq. 7), unit size
    |u_j| <= sum_i |Z_ij| (upper_i - lower_i)               implied by the box: every variable bounded

At the first level ``Z = I`` and the box is simple bounds on ``u``; below it, the box rows
are widened by QP_BOX_MARGIN, and a joint the null space does not move, ``|Z_i| <=
RANK_RTOL``, has no row. The levels above are not constraints: the values they reached are
kept by construction, to round-off. The rows are presolved (presolve.py).
"""

from __future__ import annotations

import functools

import numpy as np

from ...tolerances import QP_BOX_MARGIN
from .backends import LevelQP
from .frozen import Frozen
from .presolve import independent_equalities
from .unit_size import Level


@functools.lru_cache(maxsize=64)  # qp-cascade[quadprog]'s whole call 5.39 vs 5.66 pinv built each time (bench)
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
    b = rhs - level.J @ x
    C = c_lower = c_upper = None
    if Z is None:
        q = np.concatenate((weight * x, q_v))
        A = np.concatenate((level.J, E), axis=1)
        lb = np.concatenate((unit.lower - x, v_lower))
        ub = np.concatenate((unit.upper - x, v_upper))
    else:
        q = np.concatenate((weight * (Z.T @ x), q_v))
        A = np.concatenate((level.J @ Z, E), axis=1)
        moves = frozen.moves
        if moves is None:  # every joint moves, the usual case
            C = np.concatenate((Z, np.zeros((len(Z), nv))), axis=1)
            c_lower = unit.lower - x - QP_BOX_MARGIN
            c_upper = unit.upper - x + QP_BOX_MARGIN
        elif moves.any():
            C = np.concatenate((Z[moves], np.zeros((int(np.count_nonzero(moves)), nv))), axis=1)
            x_moves = x[moves]
            c_lower = unit.lower[moves] - x_moves - QP_BOX_MARGIN
            c_upper = unit.upper[moves] - x_moves + QP_BOX_MARGIN
        reach = unit.width @ np.abs(Z)
        lb = np.concatenate((-reach, v_lower))
        ub = np.concatenate((reach, v_upper))
    return independent_equalities(LevelQP(P=P, q=q, A=A, b=b, C=C, c_lower=c_lower, c_upper=c_upper, lb=lb, ub=ub))

