"""Polish: the exact solution of a level QP on the active set a backend found (docs/qp.md).

An interior-point or first-order backend (clarabel, piqp, proxqp, osqp) stops within its
tolerance of the optimum, a distance that the levels below see amplified where a level's
Jacobian is ill-conditioned; :func:`polish` solves the QP on the active set the backend's
multipliers show, and keeps that solution only when it checks out.
"""

from __future__ import annotations

import numpy as np

from ...tolerances import POLISH_MULTIPLIER, QP_EPS_ABS
from .backends import BackendResult, LevelQP
from .certificates import violation


def _cost(qp: LevelQP, x: np.ndarray) -> float:
    return float(0.5 * x @ qp.P @ x + qp.q @ x)


def polish(qp: LevelQP, result: BackendResult) -> bool:
    """Replace ``result.x`` and its multipliers by the exact optimum on the active set when it
    passes the checks; True when it did.

    A joint left 1.5e-5 inside the bound it is held at moved the
    next level's task error by 7e-4, a largest scale 1.8e-10 short let the level below gain
    1.6e-6. The polish reads the active set from the backend's multipliers (a constraint holds
    at the side its multiplier's sign says when the multiplier exceeds both
    ``POLISH_MULTIPLIER`` and the constraint's slack: an interior point keeps their product
    near its barrier parameter, so the two are far apart) and solves the KKT system of the QP
    with those constraints as equalities, ::

        [P  M^T] [x]   [-q]
        [M   0 ] [l] = [ r ],     M, r: the rows of A x = b and of the active constraints
                                  (two-sided rows, one-sided rows G x <= h, bounds),

    by least squares (dependent active rows allowed). The solution is taken only when it is the
    QP's optimum to round-off: every constraint within ``QP_EPS_ABS`` (relative to ``max(1,
    |data|)``), every multiplier of the sign of its side to ``POLISH_MULTIPLIER``, and a cost no
    larger than the backend's; otherwise the backend's answer stands, as OSQP's own polish does.
    """
    x, n = result.x, len(qp.q)
    assert x is not None  # polished only when optimal (backends.solve_level_qp)
    parts, rhs, sides, masks = [], [], [], []  # sides: +1 upper, -1 lower, 0 equality
    if qp.A is not None and len(qp.A):
        parts.append(qp.A)
        rhs.append(qp.b)
        sides.append(np.zeros(len(qp.A)))
    groups = []  # (multipliers, rows, lower, upper, values)
    if qp.C is not None and result.z is not None:
        assert qp.c_lower is not None and qp.c_upper is not None  # given with C (LevelQP)
        groups.append((result.z, qp.C, qp.c_lower, qp.c_upper, qp.C @ x))
    if qp.G is not None and result.z_g is not None:
        assert qp.h is not None  # given with G (LevelQP)
        groups.append((result.z_g, qp.G, np.full(len(qp.h), -np.inf), qp.h, qp.G @ x))
    if result.z_box is not None:
        groups.append((result.z_box, np.eye(n), qp.lb, qp.ub, x))
    for z, rows, lower, upper, values in groups:
        for side, bound, slack in ((1.0, upper, upper - values), (-1.0, lower, values - lower)):
            active = (side * z > np.maximum(POLISH_MULTIPLIER, slack)) & np.isfinite(bound)
            masks.append(active)
            parts.append(rows[active])
            rhs.append(bound[active])
            sides.append(np.full(int(np.count_nonzero(active)), side))
    M = np.vstack(parts) if parts else np.zeros((0, n))
    m = len(M)
    K = np.zeros((n + m, n + m))
    K[:n, :n], K[:n, n:], K[n:, :n] = qp.P, M.T, M
    solution = np.linalg.lstsq(K, np.concatenate([-qp.q, *rhs]), rcond=None)[0]
    xp, multipliers = solution[:n], solution[n:]
    signs = np.concatenate(sides) if sides else np.zeros(0)
    if not np.all(np.isfinite(xp)) or np.any(signs * multipliers < -POLISH_MULTIPLIER):
        return False
    if violation(qp, xp) > QP_EPS_ABS or _cost(qp, xp) > _cost(qp, x) + QP_EPS_ABS * max(1.0, abs(_cost(qp, x))):
        return False
    result.x = xp
    meq = qp.equalities
    result.y, at = multipliers[:meq], meq
    for i, (z, *_) in enumerate(groups):
        pair = masks[2 * i : 2 * i + 2]
        z[:] = 0.0
        for active in pair:
            k = int(np.count_nonzero(active))
            z[active] = multipliers[at : at + k]
            at += k
    return True
