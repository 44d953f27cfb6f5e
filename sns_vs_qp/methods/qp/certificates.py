"""Certificates for one level QP: feasibility of a point, LP weak duality, Farkas.

Pure numpy on a :class:`~sns_vs_qp.methods.qp.backends.types.LevelQP`
(``A x = b``, ``c_lower <= C x <= c_upper``, ``G x <= h``, ``lb <= x <= ub``), whatever backend produced
the numbers: a backend's answer is checked, never trusted. Used by the exact cascade
(cascade.py), by the presolve of the equality rows (presolve.py) and by
:func:`proved_infeasible`.
"""

from __future__ import annotations

import math

import numpy as np

from ...tolerances import CERTIFIED_FEASIBILITY
from .backends import BackendResult, LevelQP, all_finite


def _scale(*arrays) -> float:
    """``max(1, largest finite |entry|)`` of the arrays (None skipped)."""
    finite = [np.abs(a[np.isfinite(a)]) for a in arrays if a is not None]
    return max(1.0, *(float(np.max(a, initial=0.0)) for a in finite))


def violation(qp: LevelQP, x: np.ndarray) -> float:
    """Largest constraint violation of ``x`` in ``qp``, each kind relative to ``max(1, |its data|)``."""
    parts = [float(np.max(np.maximum(qp.lb - x, x - qp.ub))) / _scale(qp.lb, qp.ub)]
    if qp.A is not None:
        parts.append(float(np.max(np.abs(qp.A @ x - qp.b), initial=0.0)) / _scale(qp.b))
    if qp.C is not None:
        Cx = qp.C @ x
        parts.append(float(np.max(np.maximum(qp.c_lower - Cx, Cx - qp.c_upper))) / _scale(qp.c_lower, qp.c_upper))
    if qp.G is not None:
        parts.append(float(np.max(qp.G @ x - qp.h)) / _scale(qp.h))
    return max(0.0, *parts)


def _box_minimum(r: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
    """``min over lb <= x <= ub of r_j x_j``, per variable (0 where ``r_j = 0``, -inf where unbounded)."""
    safe_lb, safe_ub = np.where(r > 0, lb, 0.0), np.where(r < 0, ub, 0.0)
    return r * safe_lb + r * safe_ub


def _finite(v) -> np.ndarray:
    """``v`` as a float array with NaN and infinities replaced (``np.nan_to_num``), without
    the copy when every entry is finite already (the usual case)."""
    v = np.asarray(v, float)
    return v if all_finite(v) else np.nan_to_num(v)


def _lagrangian_bounds(qp: LevelQP, c: np.ndarray, y, z, z_g=None) -> list[tuple[float, float]]:
    """LP weak duality for ``min c^T x`` over the constraints of ``qp``, for the multipliers
    ``(y, z, z_g)`` and ``(-y, -z, -z_g)``: pairs ``(bound, size)``.

    With ``z = z_up - z_lo`` split by sign (``z_up, z_lo >= 0`` the multipliers of
    ``C x <= c_upper`` and ``-C x <= -c_lower``),
    ``bound = -b^T y - c_upper^T z_up + c_lower^T z_lo + sum_j min(r_j lb_j, r_j ub_j)``,
    ``- h^T z_g^+``, ``r = c + A^T y + C^T z + G^T z_g^+`` (``z_g^+`` the positive part of
    the multipliers of ``G x <= h``), is a lower bound on ``c^T x`` over the feasible set for any
    ``y`` and ``z`` (missing or misshapen multipliers count as 0); ``size`` is the sum of the
    magnitudes of its terms, the scale of its round-off. Both signs are tried so that no
    backend's sign convention matters.
    """
    m_eq, m = qp.equalities, qp.rows
    y = None if y is None or len(y) != m_eq else _finite(y)
    z = None if z is None or len(z) != m else _finite(z)
    mg = qp.one_sided_rows
    z_g = None if z_g is None or len(z_g) != mg else _finite(z_g)
    pairs = []
    # a backend's huge or infinite multipliers give a non-finite bound, which certifies nothing
    with np.errstate(over="ignore", invalid="ignore"):
        for sign in (1.0, -1.0):
            r, parts = c, []
            if m_eq:  # missing multipliers are 0: their terms too, and r has none of their part
                if y is None:
                    parts.append(np.zeros(m_eq))
                else:
                    assert qp.A is not None and qp.b is not None  # m_eq = len(A)
                    ys = y if sign > 0.0 else -y
                    r = r + qp.A.T @ ys
                    parts.append(-qp.b * ys)
            if m:
                if z is None:
                    parts.append(np.zeros(m))
                else:
                    assert qp.C is not None and qp.c_lower is not None and qp.c_upper is not None  # m = len(C)
                    zs = z if sign > 0.0 else -z
                    r = r + qp.C.T @ zs
                    parts.append(-qp.c_upper * np.maximum(zs, 0.0) + qp.c_lower * np.maximum(-zs, 0.0))
            if z_g is not None:
                assert qp.G is not None and qp.h is not None  # mg = len(G)
                zg = np.maximum(z_g if sign > 0.0 else -z_g, 0.0)
                r = r + qp.G.T @ zg
                parts.append(-qp.h * zg)
            terms = np.concatenate([*parts, _box_minimum(r, qp.lb, qp.ub)])
            bound = float(np.add.reduce(terms))
            pairs.append((bound, float(np.add.reduce(np.abs(terms))) if math.isfinite(bound) else np.inf))
    return pairs


def dual_bound(qp: LevelQP, c: np.ndarray, y, z, z_g=None) -> float:
    """The better of the two weak-duality lower bounds on ``min c^T x`` (:func:`_lagrangian_bounds`)."""
    return max(bound for bound, _ in _lagrangian_bounds(qp, c, y, z, z_g))


def farkas_margin(qp: LevelQP, y, z, z_g=None) -> float:
    """``bound / size`` of the weak-duality bound with ``c = 0``: a positive value proves the
    constraints of ``qp`` infeasible (Farkas' lemma), the ratio is the proof's relative
    margin over round-off; -inf when the multipliers prove nothing."""
    ratios = [
        bound / size if math.isfinite(bound) and size > 0.0 else -np.inf
        for bound, size in _lagrangian_bounds(qp, np.zeros(len(qp.q)), y, z, z_g)
    ]
    return float(max(ratios))


def proved_infeasible(qp: LevelQP, result: BackendResult) -> bool:
    """Whether a level QP that ``result`` did not solve is infeasible: marked so by the
    presolve, or the backend's multipliers are a Farkas certificate with the relative margin
    CERTIFIED_FEASIBILITY (certificates.farkas_margin). The multipliers of a backend that
    stopped early (iteration limit, time limit) often diverge along such a certificate: the
    level is then ``infeasible`` whatever status the backend gave."""
    return qp.infeasible or farkas_margin(qp, result.y, result.z, result.z_g) > CERTIFIED_FEASIBILITY

