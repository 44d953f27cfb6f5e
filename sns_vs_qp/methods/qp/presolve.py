"""The presolve of a level QP's equality rows: independent rows, or a proof that they are
inconsistent (docs/qp.md, *The level loop*)."""

from __future__ import annotations

import numpy as np

from ...linalg import svd
from ...tolerances import CERTIFIED_FEASIBILITY, FULL_RANK_MARGIN, QP_EPS_ABS, QP_RANK_RTOL
from .backends import LevelQP
from .certificates import farkas_margin

#: The smallest positive normal float.
_TINY = float(np.finfo(float).tiny)


def proved_independent(gram: np.ndarray | list) -> bool:
    """FULL_RANK_MARGIN's determinant test on the Gram matrix ``A A^T`` of the rows of
    ``A``: in Python floats for up to three rows (a list or an array), else numpy's
    determinant (:func:`independent_equalities`)."""
    m = len(gram)
    if m > 3:  # det(A A^T / trace) against the margin over trace: no overflow for rows of any size
        gram = np.asarray(gram)
        trace = float(gram.trace())
        scaled = float(np.linalg.det(gram / trace)) if trace > 0.0 else 0.0
        return scaled > FULL_RANK_MARGIN * max(1.0, trace) / max(trace, _TINY)
    if m == 0:
        return True
    # Python floats rather than np.linalg.det (docs/speed.md, *The QP methods' whole call*)
    gram = gram.tolist() if isinstance(gram, np.ndarray) else gram
    if m == 1:
        trace = det = gram[0][0]
    elif m == 2:
        (a, b), (c, d) = gram
        trace, det = a + d, a * d - b * c
    else:
        (a, b, c), (d, e, f), (g, h, i) = gram
        trace, det = a + e + i, a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    return det > FULL_RANK_MARGIN * max(1.0, trace) * (trace if m == 2 else trace * trace if m == 3 else 1.0)


def independent_equalities(qp: LevelQP) -> LevelQP:
    """The presolve: ``A x = b`` reduced to independent rows, ``S_r V_r^T x = U_r^T b`` from
    the SVD ``A = U S V^T`` (rank with QP_RANK_RTOL, unit size). Rows proved independent by
    the determinant of ``A A^T`` (FULL_RANK_MARGIN, the usual case; in Python floats for up
    to three rows) are kept without the SVD.

    Dependent rows come from a task whose rows repeat one another, or whose rows the
    levels above already see (a configuration-space level under a task level), and nearly
    dependent ones from an ill-conditioned task: some backends refuse both even when they
    are consistent (DAQP's exit flag -6, an overdetermined working set; proxqp and piqp
    stall). A direction of singular value below the cut moves its row by less than
    ``QP_RANK_RTOL`` times the size of the variables (a few units, every one is bounded),
    within the backends' accuracy. When the dropped part of ``b``,
    ``u = U_0 U_0^T b``, exceeds ``QP_EPS_ABS * max(1, |b|)`` and ``-u`` is a Farkas
    certificate (certificates.farkas_margin), the rows are inconsistent: the QP is
    marked ``infeasible`` and no backend is called.
    """
    assert qp.A is not None and qp.b is not None  # level_qp's rows J x + E v = rhs
    reduced = independent_rows(qp.A, qp.b)
    if reduced is None:
        return qp
    A, b, u = reduced
    inconsistent = np.max(np.abs(u)) > QP_EPS_ABS * max(1.0, np.max(np.abs(qp.b)))
    infeasible = bool(inconsistent and farkas_margin(qp, u, None) > CERTIFIED_FEASIBILITY)
    return LevelQP(P=qp.P, q=qp.q, A=A, b=b, C=qp.C, c_lower=qp.c_lower, c_upper=qp.c_upper, lb=qp.lb, ub=qp.ub,
                   G=qp.G, h=qp.h, infeasible=infeasible)


def independent_rows(A: np.ndarray, b: np.ndarray, gram=None) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """None when the rows of ``A`` are independent (:func:`proved_independent` on
    ``gram = A A^T``, computed when not given; else the SVD's rank at QP_RANK_RTOL);
    otherwise ``(S_r V_r^T, U_r^T b, U_0 U_0^T b)`` from the SVD ``A = U S V^T``: the
    independent rows, with ``|A x - b|^2 = |S_r V_r^T x - U_r^T b|^2 + |U_0^T b|^2``, and the
    part of ``b`` no ``x`` reaches (:func:`independent_equalities`)."""
    if A.shape[1] == 0:  # no variable: no row is reached
        return A[:0], b[:0], b
    # more rows than variables are dependent: no determinant to compute
    if len(A) <= A.shape[1] and proved_independent(np.dot(A, A.T) if gram is None else gram):
        return None
    U, sigma, Vt = svd(A)
    rank = int(np.count_nonzero(sigma > QP_RANK_RTOL * max(1.0, sigma[0] if len(sigma) else 0.0)))
    if rank == len(A):
        return None
    return sigma[:rank, None] * Vt[:rank], U[:, :rank].T @ b, U[:, rank:] @ (U[:, rank:].T @ b)

