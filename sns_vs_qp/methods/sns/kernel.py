"""The compiled kernel of ``sns-fast`` (:mod:`.fast`): the multi-task SNS of :mod:`.reference`
(Algorithms 1-4) in numba, and the :class:`Workspace` it runs on.

It takes the decisions of :mod:`.reference`, with the same tolerances, and computes them
otherwise: Remark 2's ``S^T = Q_S R_S``, one Gram-Schmidt row per saturated joint; the QR of
``(J_k P_bar_k)^T``, updated by Givens rotations as joints saturate; the rank test decided by
bounds on ``sigma_min`` from R, or by a one-sided Jacobi SVD where they cannot decide; with
``optimal``, the vertex step of :mod:`.optimal`. :func:`_sns_kernel` is Algorithm 3,
:func:`_configuration_space_level` Algorithm 4 and :func:`_task_level` Algorithm 1, a loop of
:func:`_projection_pass` (eq. 9), :func:`_task_scaling_factor` (Algorithm 2),
:func:`_saturate_joint`, the rank test and :func:`_release`. What it computes:
``docs/methods.md``; how it is fast: ``docs/speed.md``. :mod:`.fast` imports it (and numba) on
the first solve, so that ``import sns_vs_qp`` does not.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from ...tolerances import (
    BOX_ATOL,
    BOX_RTOL,
    DIRECTION_RTOL,
    MULTIPLIER_RTOL,
    PRIORITY_RTOL,
    RANK_RTOL,
    SCALE_ATOL,
    SNS_RANK_RTOL,
    VALUE_LIMIT,
)
from .reference import default_max_passes

#: One-sided Jacobi rotates two rows until their cosine is at machine precision ...
_EPS = float(np.finfo(np.float64).eps)
#: ... which takes a handful of sweeps on these sizes; the bound only guards the loop.
_JACOBI_SWEEPS = 60
#: numba's defaults and the fast-math flags that vectorise sums; none that assume finite numbers.
_JIT: dict[str, Any] = {"cache": True, "error_model": "numpy", "fastmath": {"reassoc", "contract"}}


# The slots of ``real``: the tolerances, given at run time so that numba's cache keeps no old value ...
_REAL_SNS_RANK_RTOL, _REAL_SCALE_ATOL, _REAL_BOX_ATOL, _REAL_BOX_RTOL = range(4)
_REAL_DIRECTION_RTOL, _REAL_PRIORITY_RTOL, _REAL_RANK_RTOL, _REAL_MULTIPLIER_RTOL = range(4, 8)
_REAL_VALUE_LIMIT = 8
_REAL_BOX = 9  # ... then lower and upper (n each), the levels' xdd, their drift (sum m_k each), the scales (l)
# The slots of ``index``: the sizes, the options (:meth:`Workspace.set_options`) and the releases ...
_INDEX_N, _INDEX_LEVELS, _INDEX_OPTIMAL, _INDEX_MAX_PASSES, _INDEX_RELEASES = range(5)
_INDEX_ROWS = 5  # ... then the levels' first rows in J (l + 1), their flags (l), the saturated joints (n)
# The work space of one call (:class:`Workspace`), addressed by name, never by views
# (each view costs a reference count in and out): the planes of ``mats`` (n x n used), numpy
# integers and not literals, so that a step compiled on its own is compiled once for every plane ...
_JP_PREV, _JP_BAR, _Q, _R, _R_INV, _C = np.arange(6)  # J_k P_{k-1}; J_k P_bar_k = (Q R)^T; R^{-1}; SVD: ^# = Q C
_Q_S, _R_S, _R_S_INV, _C_S, _S_ROWS = np.arange(6, 11)  # S^T = Q_S R_S; S^# = Q_S C_S and the rows of S (SVD)
_X, _G, _P, _P_NEXT = np.arange(11, 15)  # Jacobi rows and rotations (and a QR update's); P_{k-1}, P_k
_MATS = 15
_JACOBIANS, _LEVEL_QDD = _MATS + 1, _MATS + 2  # after the vectors: J (sum m_k rows), the command after each level
# ... and the rows of ``vecs = mats[_MATS]`` (n used).
_QDD_N, _QDD_N_BAR, _QDD_TILDE, _QDD_BAR, _A, _B, _BEST_A, _BEST_B = range(8)  # best pass: b + s_k^* a
_Z_S, _V, _XDD, _X_TASK, _SCRATCH, _QDD, _QDD_K, _SIGMA = range(8, 16)  # R_S^{-T} qdd_N; Gram-Schmidt; ...
# The box and the joints' flags are rows too (and not offsets into ``real`` and ``index``), so
# that the loops over the joints index them by the loop's counter alone: numba's wrap-around of
# a negative index, kept for ``offset + t``, stops those loops from vectorising.
_LOWER, _UPPER, _LOWER_SLACK, _UPPER_SLACK = range(16, 20)  # the box and its box_slack
_ENABLED, _CANDIDATE = range(20, 22)  # 1.0 or 0.0: the joint is enabled (W), a candidate of Algorithm 2
_AT_UPPER = 22  # 1.0 or 0.0: the saturated joint is at its upper bound (the vertex step's signs)
_VECS = 23


@njit(inline="always", **_JIT)
def _level_rows(index, k):
    """``(first, m, xdd, drift)`` of level k: its first row in J, its rows, and the slots of its
    ``xdd`` and ``drift`` in ``real``."""
    n, levels = index[_INDEX_N], index[_INDEX_LEVELS]
    first = index[_INDEX_ROWS + k]
    xdd = _REAL_BOX + 2 * n + first
    return first, index[_INDEX_ROWS + k + 1] - first, xdd, xdd + index[_INDEX_ROWS + levels]


@njit(inline="always", **_JIT)
def _is_configuration_space(index, k):
    """Level k is a configuration-space task (Algorithm 4)."""
    return index[_INDEX_ROWS + index[_INDEX_LEVELS] + 1 + k] != 0


@njit(inline="always", **_JIT)
def _scales_slot(index):
    """The slot of ``real`` from which the scales of the levels are written."""
    return _REAL_BOX + 2 * index[_INDEX_N] + 2 * index[_INDEX_ROWS + index[_INDEX_LEVELS]]


@njit(inline="always", **_JIT)
def _saturated_slot(index):
    """The slot of ``index`` from which the saturated joints of a level are listed."""
    return _INDEX_ROWS + 2 * index[_INDEX_LEVELS] + 1


# --------------------------------------------------------------------------- linear algebra
# Every orthonormal basis is stored by rows (vector c of the basis Q is ``mats[Q, c, :]``),
# so that the loops over n read and write contiguous memory.
@njit(inline="always", **_JIT)
def _orthogonalise(mats, Q, k, vecs, v, n, coefficients):
    """One pass of classical Gram-Schmidt of the vector ``v`` (overwritten) against the rows
    ``Q[:k]``, its coefficients added to ``vecs[coefficients, :k]``."""
    for i in range(k):
        c = 0.0
        for t in range(n):
            c += mats[Q, i, t] * vecs[v, t]
        vecs[coefficients, i] += c
        for t in range(n):
            vecs[v, t] -= c * mats[Q, i, t]


@njit(inline="always", **_JIT)
def _norm(vecs, v, n):
    """``|vecs[v, :n]|``."""
    acc = 0.0
    for t in range(n):
        acc += vecs[v, t] * vecs[v, t]
    return np.sqrt(acc)


@njit(inline="always", **_JIT)
def _store_row(mats, Q, R, k, vecs, v, n, norm):
    """``R[k, k] = norm`` and ``Q[k] = v / norm`` (0 when ``norm = 0``). Returns ``norm``."""
    mats[R, k, k] = norm
    inv = 1.0 / norm if norm > 0.0 else 0.0
    for t in range(n):
        mats[Q, k, t] = vecs[v, t] * inv
    return norm


@njit(inline="always", **_JIT)
def _append_orthonormal(mats, Q, R, k, vecs, v, n):
    """Gram-Schmidt, reorthogonalised once, of the vector ``v`` (overwritten) against the rows
    ``Q[:k]``: its coefficients go to ``R[:k, k]``, the norm of what is left to ``R[k, k]`` and
    that part, normalised, to ``Q[k]``. Returns ``R[k, k]``."""
    for i in range(k):
        vecs[_SCRATCH, i] = 0.0
    _orthogonalise(mats, Q, k, vecs, v, n, _SCRATCH)
    _orthogonalise(mats, Q, k, vecs, v, n, _SCRATCH)
    for i in range(k):
        mats[R, i, k] = vecs[_SCRATCH, i]
    return _store_row(mats, Q, R, k, vecs, v, n, _norm(vecs, v, n))


@njit(inline="always", **_JIT)
def _append_saturated_row(mats, vecs, j, k, n):
    """Row k of ``Q_S`` (Remark 2's ``S^T = Q_S R_S``, module docstring) for the saturated joint
    j: ``P_{k-1} e_j`` orthogonalised against ``Q_S[:k]``. Each row of ``Q_S`` lies in the
    range of the projector ``P_{k-1}``, so that its coefficient ``Q_S[i] . P_{k-1} e_j`` is
    ``(P_{k-1} Q_S[i])_j = Q_S[i, j]``: the first pass of Gram-Schmidt reads them instead of
    computing k inner products (and skips the zero ones: on the first level, ``P_0 = I``,
    they all are). A second pass, with inner products, is run only when the first has
    removed more than half of the vector's norm, the case where round-off could leave it off
    orthogonal by more than a few ulps ("twice is enough", Kahan and Parlett). Returns
    ``R_S[k, k]``."""
    for t in range(n):
        vecs[_V, t] = mats[_P, j, t]
    before = _norm(vecs, _V, n)
    for i in range(k):
        c = mats[_Q_S, i, j]
        vecs[_SCRATCH, i] = c
        if c != 0.0:
            for t in range(n):
                vecs[_V, t] -= c * mats[_Q_S, i, t]
    after = _norm(vecs, _V, n)
    if after < 0.5 * before:
        _orthogonalise(mats, _Q_S, k, vecs, _V, n, _SCRATCH)
        after = _norm(vecs, _V, n)
    for i in range(k):
        mats[_R_S, i, k] = vecs[_SCRATCH, i]
    return _store_row(mats, _Q_S, _R_S, k, vecs, _V, n, after)


@njit(inline="always", **_JIT)
def _append_inverse_column(mats, R_inv, k, vecs, column, diagonal):
    """Column k of ``R^{-1}`` (upper triangular) from its first k columns, for the column
    ``R[:k, k] = vecs[column, :k]`` and ``R[k, k] = diagonal``: ``R^{-1}[:k, k] = -R^{-1}[:k, :k]
    R[:k, k] / R[k, k]``, a dot product of contiguous rows per entry. Returns the squared norm
    of that column, a term of ``|R^{-1}|_F^2``; infinite when ``R[k, k] = 0``."""
    if diagonal == 0.0:
        return np.inf
    inv = 1.0 / diagonal
    mats[R_inv, k, k] = inv
    total = inv * inv
    zero = True  # on the first level, R_S = I: its column is 0 and so is that of R_S^{-1}
    for t in range(k):
        zero = zero and vecs[column, t] == 0.0
    for i in range(k):
        if zero:
            mats[R_inv, i, k] = 0.0
            continue
        c = 0.0
        for t in range(k - i):  # (a loop from 0: numba's range(i, k) does not vectorise)
            c += mats[R_inv, i, i + t] * vecs[column, i + t]
        mats[R_inv, i, k] = -c * inv
        total += mats[R_inv, i, k] * mats[R_inv, i, k]
    return total


@njit(inline="always", **_JIT)
def _inverse_and_bounds(mats, m, R, R_inv, vecs):
    """``R^{-1}`` of the m x m triangle R, and ``(sigma_low, r_min)``: ``sigma_low = 1 /
    |R^{-1}|_F <= sigma_min(R) <= r_min = min_i |r_ii|`` (0, 0 when some ``r_ii = 0``)."""
    inv_fro2 = 0.0
    r_min = np.inf
    for i in range(m):
        r_min = min(r_min, abs(mats[R, i, i]))
        for t in range(i):
            vecs[_SCRATCH, t] = mats[R, t, i]
        inv_fro2 += _append_inverse_column(mats, R_inv, i, vecs, _SCRATCH, mats[R, i, i])
    if r_min == 0.0:
        return 0.0, 0.0
    return 1.0 / np.sqrt(inv_fro2), r_min


@njit(**_JIT)
def _qr_rows(mats, A, m, n, Q, R, R_inv, vecs, v):
    """``A[:m]^T = Q^T R`` (Q by rows), so that ``A^# = Q^T R^{-T}`` when A has full row rank
    (:func:`_apply_qr_pinv`). Returns ``(sigma_low, r_min)`` of :func:`_inverse_and_bounds` (0, 0 when a row
    depends exactly on those above it)."""
    for i in range(m):
        for t in range(n):
            vecs[v, t] = mats[A, i, t]
        if _append_orthonormal(mats, Q, R, i, vecs, v, n) == 0.0:
            return 0.0, 0.0
    return _inverse_and_bounds(mats, m, R, R_inv, vecs)


@njit(**_JIT)
def _qr_remove_direction(mats, m, n, vecs, q, joint, r_qq, sigma_low, tol):
    """The QR of ``(J_k P_bar_k)^T = Q^T R`` (planes ``_Q``, ``_R``, m >= 1) after ``P_bar_k``
    loses the direction ``u = Q_S[q]`` (eq. 10 by Remark 2: ``P_bar_k - u u^T``), in O(n m)
    instead of the O(n m^2) of a new factorisation; then ``(sigma_low, r_min)`` as
    :func:`_qr_rows` returns them, for ``sigma_low`` the bound of the QR before.

    u is ``(P_{k-1} e_joint - Q_S[:q]^T R_S[:q, q]) / r_qq`` (row q of
    :func:`_append_saturated_row`), and ``Q u = Q[:, joint] / r_qq`` costs no inner product:
    the rows of Q lie in the range of ``P_bar_k``, that of ``P_{k-1}`` without the rows
    ``Q_S[:q]``. Round-off of Q enters it divided by ``r_qq``: for ``r_qq < 1/2``, ``Q u`` is
    computed instead.

    ``(I - u u^T) Q^T R = [Q^T e] (I - z z^T) [R; 0]`` with ``z = [Q u; rho]`` and ``rho e`` the
    part of u outside the rows of Q. Givens rotations ``G`` in the planes (i, i + 1), from the
    last, take z to ``e_1``; ``G [R; 0]`` is upper Hessenberg and ``G (I - z z^T) [R; 0]`` is
    the same without its first row. The new R is rows 1..m of ``G [R; 0]``, an upper
    triangle, and the new Q rows 1..m of ``G [Q; e]`` (the update of a QR by a rank one,
    Golub and Van Loan, *Matrix Computations*, section 6.5).

    The bound needs no ``R^{-1}``: the new ``R^T R`` is ``R^T (I - z z^T) R`` of the old R, and
    ``1 - |Q u|^2 = rho^2``, so that ``sigma_min`` of the new R is at least ``rho`` times that of
    the old one, ``>= rho sigma_low``. Only when that does not exceed ``tol`` (the rank test's
    ``SNS_RANK_RTOL max(1, |J_k|_F)``) is ``R^{-1}`` computed for :func:`_inverse_and_bounds`'s
    bound, O(m^3)."""
    z, e, y = _SCRATCH, _V, _X_TASK
    for t in range(n):
        vecs[e, t] = mats[_Q_S, q, t]
    if r_qq >= 0.5:  # z = Q u and e = u - Q^T z, |u| = 1 ...
        for i in range(m):
            z_i = vecs[z, i] = mats[_Q, i, joint] / r_qq
            for t in range(n):
                vecs[e, t] -= z_i * mats[_Q, i, t]
    else:
        for i in range(m):
            vecs[z, i] = 0.0
        _orthogonalise(mats, _Q, m, vecs, e, n, z)
    below = _norm(vecs, e, n)  # (z[i + 1] as the rotations go up: rho first)
    if below < 0.5:  # ... reorthogonalised when that lost more than half of u ("twice is enough")
        _orthogonalise(mats, _Q, m, vecs, e, n, z)
        below = _norm(vecs, e, n)
    sigma_low *= below
    inv = 1.0 / below if below > 0.0 else 0.0
    for t in range(n):
        vecs[e, t] *= inv
    for t in range(m):  # row m of [R; 0]
        vecs[y, t] = 0.0
    for i in range(m - 1, -1, -1):  # the rotations' coefficients depend on z alone ...
        h = np.hypot(vecs[z, i], below)
        cos, sin = (vecs[z, i] / h, below / h) if h > 0.0 else (1.0, 0.0)
        below = h
        mats[_G, 0, i], mats[_G, 1, i] = cos, sin
        for t in range(m - i):  # rows i and i + 1 of R, the latter carried in y (loops from 0: numba's
            r_i, r_j = mats[_R, i, i + t], vecs[y, i + t]  # range(i, m) does not vectorise)
            mats[_R, i, i + t] = cos * r_j - sin * r_i
            vecs[y, i + t] = cos * r_i + sin * r_j
    for p in range(m // 2):  # ... so that Q takes them two at a time, row m carried in e
        i = m - 1 - 2 * p
        cos, sin = mats[_G, 0, i], mats[_G, 1, i]
        cos2, sin2 = mats[_G, 0, i - 1], mats[_G, 1, i - 1]
        for t in range(n):
            q_i, q_j, q_k = mats[_Q, i, t], vecs[e, t], mats[_Q, i - 1, t]
            mats[_Q, i, t] = cos * q_j - sin * q_i
            q_j = cos * q_i + sin * q_j
            mats[_Q, i - 1, t] = cos2 * q_j - sin2 * q_k
            vecs[e, t] = cos2 * q_k + sin2 * q_j
    if m % 2:
        cos, sin = mats[_G, 0, 0], mats[_G, 1, 0]
        for t in range(n):
            q_i, q_j = mats[_Q, 0, t], vecs[e, t]
            mats[_Q, 0, t] = cos * q_j - sin * q_i
            vecs[e, t] = cos * q_i + sin * q_j
    if sigma_low <= tol:
        return _inverse_and_bounds(mats, m, _R, _R_INV, vecs)
    r_min = np.inf
    for i in range(m):
        r_min = min(r_min, abs(mats[_R, i, i]))
    return sigma_low, r_min


@njit(**_JIT)
def _jacobi_rows(mats, X, G, m, n):
    """One-sided Jacobi on the rows of ``X[:m]``: rotations ``G`` (m x m, orthogonal) with
    ``G X_in = X_out`` and the rows of ``X_out`` orthogonal. ``X_in = G^T X_out`` is then an
    SVD: singular values the row norms of ``X_out``, left vectors the rows of G."""
    for i in range(m):
        for j in range(m):
            mats[G, i, j] = 0.0
        mats[G, i, i] = 1.0
    for _ in range(_JACOBI_SWEEPS):
        rotated = False
        for i in range(m - 1):
            for j in range(i + 1, m):
                alpha = 0.0
                beta = 0.0
                gamma = 0.0
                for t in range(n):
                    alpha += mats[X, i, t] * mats[X, i, t]
                    beta += mats[X, j, t] * mats[X, j, t]
                    gamma += mats[X, i, t] * mats[X, j, t]
                if abs(gamma) <= _EPS * np.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                if zeta >= 0.0:
                    tan = 1.0 / (zeta + np.hypot(1.0, zeta))
                else:
                    tan = -1.0 / (-zeta + np.hypot(1.0, zeta))
                cos = 1.0 / np.hypot(1.0, tan)
                sin = cos * tan
                for t in range(n):
                    x_i, x_j = mats[X, i, t], mats[X, j, t]
                    mats[X, i, t] = cos * x_i - sin * x_j
                    mats[X, j, t] = sin * x_i + cos * x_j
                for t in range(m):
                    g_i, g_j = mats[G, i, t], mats[G, j, t]
                    mats[G, i, t] = cos * g_i - sin * g_j
                    mats[G, j, t] = sin * g_i + cos * g_j
        if not rotated:
            break


@njit(inline="always", **_JIT)
def _row_norm(mats, X, i, n):
    """The norm of row i of plane X: a singular value after :func:`_jacobi_rows`."""
    acc = 0.0
    for t in range(n):
        acc += mats[X, i, t] * mats[X, i, t]
    return np.sqrt(acc)


@njit(**_JIT)
def _svd_pinv(mats, A, m, n, tol, Q, C):
    """:func:`~sns_vs_qp.linalg.pinv_rank` of ``A[:m]`` by one-sided Jacobi: singular values
    ``> tol`` are kept; ``A^# = Q[:rank]^T C[:rank, :m]`` with the rows of Q orthonormal (a
    basis of the row space); the kept singular values go to ``vecs[_SIGMA]``. Returns ``(rank,
    dropped)``, ``dropped`` the largest singular value not kept."""
    for i in range(m):
        for t in range(n):
            mats[_X, i, t] = mats[A, i, t]
    _jacobi_rows(mats, _X, _G, m, n)
    rank = 0
    dropped = 0.0
    for i in range(m):
        sigma = _row_norm(mats, _X, i, n)
        if sigma > tol:
            for t in range(n):
                mats[Q, rank, t] = mats[_X, i, t] / sigma
            for j in range(m):
                mats[C, rank, j] = mats[_G, i, j] / sigma
            mats[_MATS, _SIGMA, rank] = sigma
            rank += 1
        else:
            dropped = max(dropped, sigma)
    return rank, dropped


@njit(**_JIT)
def _spectral_norm(J, first, m, n, mats):
    """``|J_k|``, the largest singular value of ``J[first : first + m]`` (one-sided Jacobi)."""
    for i in range(m):
        for t in range(n):
            mats[_X, i, t] = J[first + i, t]
    _jacobi_rows(mats, _X, _G, m, n)
    largest = 0.0
    for i in range(m):
        largest = max(largest, _row_norm(mats, _X, i, n))
    return largest


@njit(inline="always", **_JIT)
def _apply_pinv(mats, Q, C, rank, m, n, vecs, x, out, x2=-1, out2=-1):
    """``out = A^# x = Q^T (C x)`` (vectors of ``vecs``), and ``out2 = A^# x2`` in the same
    sweep over Q when ``x2 >= 0``."""
    pair = x2 >= 0
    for t in range(n):
        vecs[out, t] = 0.0
        if pair:
            vecs[out2, t] = 0.0
    for c in range(rank):
        acc = 0.0
        acc2 = 0.0
        for i in range(m):
            acc += mats[C, c, i] * vecs[x, i]
            if pair:
                acc2 += mats[C, c, i] * vecs[x2, i]
        for t in range(n):
            vecs[out, t] += acc * mats[Q, c, t]
            if pair:
                vecs[out2, t] += acc2 * mats[Q, c, t]


@njit(**_JIT)
def _apply_svd_pinv(mats, rank, m, n, vecs):
    """:func:`_projection_pass`'s ``(J_k P_bar_k)^#`` from the SVD of rank ``rank`` (:func:`_apply_pinv`),
    compiled on its own: the pass inlines only the QR's."""
    _apply_pinv(mats, _Q, _C, rank, m, n, vecs, _X_TASK, _B, _XDD, _A)


@njit(inline="always", **_JIT)
def _apply_qr_pinv(mats, m, n, vecs, x, out, x2, out2):
    """``out = A^# x`` and ``out2 = A^# x2`` for ``A^T = Q^T R`` of full row rank (planes ``_Q``,
    ``_R``, :func:`_qr_rows`): ``A^# = Q^T R^{-T}``, ``R^T y = x`` solved by forward substitution
    (in ``vecs[_SCRATCH]`` and ``vecs[_V]``), then ``out = Q^T y``: O(m^2 + n m), without ``R^{-1}``."""
    y, y2 = _SCRATCH, _V
    for i in range(m):
        vecs[y, i] = vecs[x, i]
        vecs[y2, i] = vecs[x2, i]
    for i in range(m):  # y_i = (x_i - sum_{c < i} R[c, i] y_c) / R[i, i], by rows of R
        inv = 1.0 / mats[_R, i, i]
        y_i = vecs[y, i] = vecs[y, i] * inv
        y2_i = vecs[y2, i] = vecs[y2, i] * inv
        for t in range(m - 1 - i):  # (a loop from 0: numba's range(i + 1, m) does not vectorise)
            vecs[y, i + 1 + t] -= mats[_R, i, i + 1 + t] * y_i
            vecs[y2, i + 1 + t] -= mats[_R, i, i + 1 + t] * y2_i
    for t in range(n):
        vecs[out, t] = 0.0
        vecs[out2, t] = 0.0
    for c in range(m):
        y_c, y2_c = vecs[y, c], vecs[y2, c]
        for t in range(n):
            vecs[out, t] += y_c * mats[_Q, c, t]
            vecs[out2, t] += y2_c * mats[_Q, c, t]


@njit(**_JIT)
def _remove_row_space(mats, M, Q, rank, n, out):
    """``out = M - Q^T Q`` for a symmetric M (eq. 3 with the row space basis Q of ``J_k P_{k-1}``):
    the upper triangle is computed and mirrored, the numbers of computing both triangles
    (the terms of ``(s, t)`` and ``(t, s)`` are the same products in the same order) in half the
    time, and ``out`` is symmetric."""
    for s in range(n):
        for t in range(n - s):  # (loops from 0: numba's range(s, n) does not vectorise)
            mats[out, s, s + t] = mats[M, s, s + t]
        for c in range(rank):
            q_s = mats[Q, c, s]
            for t in range(n - s):
                mats[out, s, s + t] -= q_s * mats[Q, c, s + t]
        for t in range(s):
            mats[out, s, t] = mats[out, t, s]


@njit(inline="always", **_JIT)
def _project_out(J, first, m, n, mats, Q, c, A):
    """``A -= (J q) q^T`` with ``q = Q[c]``: ``J P_bar`` after ``P_bar -= q q^T``."""
    for i in range(m):
        Jq = 0.0
        for t in range(n):
            Jq += J[first + i, t] * mats[Q, c, t]
        for t in range(n):
            mats[A, i, t] -= Jq * mats[Q, c, t]


@njit(inline="always", **_JIT)
def _project_out_rows(J, first, m, n, mats, done, r):
    """``J_k P_bar_k`` in ``mats[_JP_BAR]``, which holds it without the rows ``Q_S[done:r]``: they
    are taken out now (:func:`_project_out`, in the order they came). The plane is read only
    when the QR of ``J_k P_bar_k`` is computed anew or an SVD decides, so that the passes
    updating the QR skip its O(n m) update. Returns r, the rows taken out."""
    for c in range(done, r):
        _project_out(J, first, m, n, mats, _Q_S, c, _JP_BAR)
    return r


# --------------------------------------------------------------------------- Algorithm 2
# The loops over the joints of a pass are written without branches (selects, ``&`` and ``|`` of
# booleans), so that they vectorise: their tests depend on the signs of a and b, which the
# branch predictor cannot guess. They compute the same numbers in the same order.
@njit(inline="always", **_JIT)
def _read_line(n, vecs, a, b, scale_atol):
    """:func:`~sns_vs_qp.methods.sns.scaling.read_line` on the vectors ``a``, ``b`` of ``vecs``
    (overwritten)."""
    a_max = 0.0
    b_max = 0.0
    for i in range(n):
        a_max = max(a_max, abs(vecs[a, i]))
        b_max = max(b_max, abs(vecs[b, i]))
    a_zero = scale_atol * a_max
    b_round = scale_atol * b_max
    for i in range(n):
        a_i, b_i = vecs[a, i], vecs[b, i]
        zero = abs(a_i) <= a_zero
        slack = b_round if zero else 0.0
        vecs[a, i] = 0.0 if zero else a_i
        lower, upper = vecs[_LOWER, i], vecs[_UPPER, i]
        at_lower = abs(b_i - lower) <= vecs[_LOWER_SLACK, i] + slack
        at_upper = abs(b_i - upper) <= vecs[_UPPER_SLACK, i] + slack
        vecs[b, i] = lower if at_lower else (upper if at_upper else b_i)


@njit(inline="always", **_JIT)
def _task_scaling_factor(n, vecs, a, b, candidates, scale_atol, s_low, s_high):
    """Algorithm 2, as :func:`~sns_vs_qp.methods.sns.scaling.task_scaling_factor`, on the read
    line ``a``, ``b`` of ``vecs``, within the scales ``[s_low, s_high]``: returns ``(scale,
    critical)``. The candidates are the joints ``t`` with ``vecs[candidates, t] != 0``, every
    joint when ``candidates < 0``."""
    s_min, s_max = _V, _SCRATCH  # S_min,i and S_max,i of each joint, then their extremes
    for i in range(n):  # (two divisions a joint, vectorised: this loop has no reduction)
        a_i, b_i = vecs[a, i], vecs[b, i]
        lower, upper = vecs[_LOWER, i], vecs[_UPPER, i]
        negative = a_i < 0.0
        s_min_i = ((upper + vecs[_UPPER_SLACK, i] - b_i) if negative else (lower - vecs[_LOWER_SLACK, i] - b_i)) / a_i
        s_max_i = ((lower - b_i) if negative else (upper - b_i)) / a_i
        inside = (b_i >= lower) & (b_i <= upper)
        still = a_i == 0.0
        vecs[s_min, i] = (-np.inf if inside else np.inf) if still else s_min_i
        vecs[s_max, i] = (np.inf if inside else -np.inf) if still else s_max_i
    smin, smax = s_low, s_high
    every = candidates < 0
    flags = max(candidates, 0)  # (a row read in vain when every joint is one)
    smallest, pool = np.inf, 0
    for i in range(n):
        smin = max(smin, vecs[s_min, i])
        smax = min(smax, vecs[s_max, i])
        candidate = every | (vecs[flags, i] != 0.0)
        smallest = min(smallest, vecs[s_max, i] if candidate else np.inf)
        pool += candidate
    scale = 0.0 if (smin > smax or smax < 0.0 or smin > 1.0) else min(smax, 1.0)
    if scale <= scale_atol:
        scale = 0.0
    if pool == 0:
        return scale, -1
    for i in range(n):  # the first candidate of the tie
        if (every or vecs[flags, i] != 0.0) and vecs[s_max, i] <= smallest + scale_atol:
            return scale, i
    return scale, -1


@njit(**_JIT)
def _followed_scales(real, J, first, m, n, mats, vecs, xdd, drift, rank0):
    """The direction rule, :func:`~sns_vs_qp.methods.sns.scaling.followed_scales`, from the
    pseudoinverse of ``J_k P_{k-1}`` of rank ``rank0`` (its kept left singular vectors are
    ``sigma_c C[c, :]``, ``C`` the plane ``_C``): returns ``(lo, hi)``, empty (``lo > hi``) when no
    scale follows. ``y`` and ``z`` go to ``vecs[_X_TASK]`` and ``vecs[_V]``."""
    rank_rtol, direction_rtol = real[_REAL_SNS_RANK_RTOL], real[_REAL_DIRECTION_RTOL]
    xdd_norm = 0.0
    for i in range(m):
        xdd_norm += real[xdd + i] * real[xdd + i]
    xdd_norm = np.sqrt(xdd_norm)
    budget = direction_rtol * (1.0 + xdd_norm)
    if rank0 == m:
        return -np.inf, np.inf
    for i in range(m):  # y = xdd_k and z = drift_k + J_k qdd_{k-1}, then their parts outside the range
        vecs[_X_TASK, i] = real[xdd + i]
        acc = real[drift + i]
        for t in range(n):
            acc += J[first + i, t] * vecs[_QDD, t]
        vecs[_V, i] = acc
    for c in range(rank0):
        sigma = vecs[_SIGMA, c]
        uy = 0.0
        uz = 0.0
        for i in range(m):
            uy += sigma * mats[_C, c, i] * real[xdd + i]
            uz += sigma * mats[_C, c, i] * vecs[_V, i]
        for i in range(m):
            vecs[_X_TASK, i] -= uy * sigma * mats[_C, c, i]
            vecs[_V, i] -= uz * sigma * mats[_C, c, i]
    yy = 0.0
    zz = 0.0
    yz = 0.0
    for i in range(m):
        yy += vecs[_X_TASK, i] * vecs[_X_TASK, i]
        zz += vecs[_V, i] * vecs[_V, i]
        yz += vecs[_X_TASK, i] * vecs[_V, i]
    y_norm = np.sqrt(yy)
    if y_norm <= budget / 2:
        if np.sqrt(zz) <= budget / 2:
            return -np.inf, np.inf
        return np.inf, -np.inf
    if y_norm <= rank_rtol * (1.0 + xdd_norm):
        return np.inf, -np.inf
    s_c = yz / (y_norm * y_norm)
    miss = 0.0
    for i in range(m):
        d = vecs[_V, i] - s_c * vecs[_X_TASK, i]
        miss += d * d
    width = budget / (2 * y_norm)
    if s_c <= width or np.sqrt(miss) > budget / 2:
        return np.inf, -np.inf
    return s_c - width, s_c + width


@njit(**_JIT)
def _keeps_levels(real, J, index, vecs, scales, k):
    """The priority guard, :func:`~sns_vs_qp.methods.sns.scaling.keeps_levels`, for the command
    ``vecs[_QDD_K]`` of level k."""
    n, priority_rtol = index[_INDEX_N], real[_REAL_PRIORITY_RTOL]
    qdd_norm = 0.0
    for t in range(n):
        qdd_norm += vecs[_QDD_K, t] * vecs[_QDD_K, t]
    qdd_norm = np.sqrt(qdd_norm)
    for j in range(k + 1):
        if scales[j] <= 0.0 or _is_configuration_space(index, j):
            continue
        first, m, xdd, drift = _level_rows(index, j)
        miss = 0.0
        fro = 0.0
        xdd_norm = 0.0
        for i in range(m):
            acc = real[drift + i] - scales[j] * real[xdd + i]
            for t in range(n):
                acc += J[first + i, t] * vecs[_QDD_K, t]
                fro += J[first + i, t] * J[first + i, t]
            miss += acc * acc
            xdd_norm += real[xdd + i] * real[xdd + i]
        if np.sqrt(miss) + _EPS * m * n * np.sqrt(fro) * qdd_norm > priority_rtol * (1.0 + np.sqrt(xdd_norm)):
            return False
    return True


# --------------------------------------------------------------------------- the levels
@njit(**_JIT)
def _saturation_by_svd(J, first, m, n, r, rank_rtol, mats, vecs, index, sat):
    """Eqs. (9)-(10) for the r saturated joints ``index[sat : sat + r]`` through the SVD of S,
    as :func:`~sns_vs_qp.methods.sns.reference.saturation_null_space` (the fallback of Remark 2 when
    the saturated rows of ``P_{k-1}`` are not certified independent): ``qdd_N_bar = S^#
    qdd_N`` and ``J P_bar = J P_{k-1} - (J Q_S) Q_S^T``. Returns the rank of S."""
    for c in range(r):
        joint = index[sat + c]
        for t in range(n):
            mats[_S_ROWS, c, t] = mats[_P, joint, t]
        vecs[_X_TASK, c] = vecs[_QDD_N, joint]
    rank_S, _ = _svd_pinv(mats, _S_ROWS, r, n, rank_rtol, _Q_S, _C_S)
    _apply_pinv(mats, _Q_S, _C_S, rank_S, r, n, vecs, _X_TASK, _QDD_N_BAR)
    for i in range(m):
        for t in range(n):
            mats[_JP_BAR, i, t] = mats[_JP_PREV, i, t]
    for c in range(rank_S):
        _project_out(J, first, m, n, mats, _Q_S, c, _JP_BAR)
    return rank_S


@njit(inline="always", **_JIT)
def _factor_saturated_row(mats, vecs, j, r, n, rank_rtol, inv_fro2_S):
    """Remark 2's ``S^T = Q_S R_S`` and ``R_S^{-1}`` for the saturated joint j, the (r + 1)-th:
    one more column of each. Returns ``(R_S[r, r], |R_S^{-1}|_F^2, certified)``, ``certified``
    while ``R_S`` is certified of full rank (``1 / |R_S^{-1}|_F > SNS_RANK_RTOL``)."""
    r_jj = _append_saturated_row(mats, vecs, j, r, n)
    inv_fro2_S += _append_inverse_column(mats, _R_S_INV, r, vecs, _SCRATCH, r_jj)
    return r_jj, inv_fro2_S, inv_fro2_S < np.inf and 1.0 / np.sqrt(inv_fro2_S) > rank_rtol


@njit(inline="always", **_JIT)
def _saturate_by_remark_2(mats, vecs, j, r, n, rank_rtol, inv_fro2_S):
    """Eqs. (9)-(10) by Remark 2 for the saturated joint j, the (r + 1)-th:
    :func:`_factor_saturated_row`, and, while ``R_S`` is certified of full rank, one more step of
    ``qdd_N_bar = Q_S R_S^{-T} qdd_N``. Returns what :func:`_factor_saturated_row` returns."""
    r_jj, inv_fro2_S, certified = _factor_saturated_row(mats, vecs, j, r, n, rank_rtol, inv_fro2_S)
    if certified:
        acc = vecs[_QDD_N, j]
        for i in range(r):
            acc -= mats[_R_S, i, r] * vecs[_Z_S, i]
        vecs[_Z_S, r] = acc / r_jj
        for t in range(n):
            vecs[_QDD_N_BAR, t] += mats[_Q_S, r, t] * vecs[_Z_S, r]
    return r_jj, inv_fro2_S, certified


@njit(**_JIT)
def _wrong_sign_joint(real, J, first, m, n, mats, vecs, index, sat, r, rank, remark_2, rank_S):
    """The vertex step of ``sns-optimal``, :func:`~sns_vs_qp.methods.sns.optimal.wrong_sign_joint`:
    the saturated joint (of ``index[sat : sat + r]``) whose KKT multiplier ``mu_i`` of the
    largest scale has the wrong sign, the most negative one, or -1.

    ``J_k P_bar_k`` is in ``mats[_JP_BAR]`` and its pseudoinverse of the rank rule, of rank
    ``rank``, is ``Q^T C`` (planes ``_Q``, ``_C``, by :func:`_svd_pinv`); ``y = xdd_k - J_k P_bar_k
    (J_k P_bar_k)^# xdd_k``, ``lambda = -y / (y^T xdd_k)`` and ``mu = -S^{#T} w``, ``w = P_{k-1}
    J_k^T lambda``, with ``S^{#T} = R_S^{-1} Q_S^T`` of Remark 2 (``remark_2``) or ``C_S^T Q_S^T``
    of the SVD of S (the plane ``_Q_S`` holds the columns of ``Q_S`` as its rows)."""
    y_rtol, multiplier_rtol = real[_REAL_RANK_RTOL], real[_REAL_MULTIPLIER_RTOL]
    p, y, v, w, g = _A, _X_TASK, _B, _QDD_TILDE, _QDD_BAR
    _apply_pinv(mats, _Q, _C, rank, m, n, vecs, _XDD, p)
    yy = 0.0
    xx = 0.0
    yx = 0.0
    for i in range(m):
        acc = vecs[_XDD, i]
        for t in range(n):
            acc -= mats[_JP_BAR, i, t] * vecs[p, t]
        vecs[y, i] = acc
        yy += acc * acc
        xx += vecs[_XDD, i] * vecs[_XDD, i]
        yx += acc * vecs[_XDD, i]
    if np.sqrt(yy) <= y_rtol * max(1.0, np.sqrt(xx)):
        return -1  # the lost rank does not block the scale: no certificate either way
    for t in range(n):  # v = J_k^T lambda, lambda = -y / (y^T xdd_k)
        vecs[v, t] = 0.0
    for i in range(m):
        lam = -vecs[y, i] / yx
        for t in range(n):
            vecs[v, t] += J[first + i, t] * lam
    for s in range(n):  # w = P_{k-1} v
        acc = 0.0
        for t in range(n):
            acc += mats[_P, s, t] * vecs[v, t]
        vecs[w, s] = acc
    rows = r if remark_2 else rank_S
    for c in range(rows):  # g = Q_S w
        acc = 0.0
        for t in range(n):
            acc += mats[_Q_S, c, t] * vecs[w, t]
        vecs[g, c] = acc
    mu_max = 0.0
    for c in range(r):  # mu of the c-th saturated joint, in vecs[_V, c]
        acc = 0.0
        if remark_2:
            for d in range(r - c):  # (R_S^{-1} is upper triangular; a loop from 0)
                acc -= mats[_R_S_INV, c, c + d] * vecs[g, c + d]
        else:
            for d in range(rows):
                acc -= mats[_C_S, d, c] * vecs[g, d]
        vecs[_V, c] = acc
        mu_max = max(mu_max, abs(acc))
    threshold = -multiplier_rtol * (1.0 + mu_max)
    chosen, most = -1, np.inf
    for c in range(r):  # the most negative of the wrong signs, the first joint of a tie
        joint = index[sat + c]
        signed = vecs[_V, c] if vecs[_AT_UPPER, joint] != 0.0 else -vecs[_V, c]
        if signed < threshold and (signed < most or (signed == most and joint < chosen)):
            chosen, most = joint, signed
    return chosen


@njit(inline="always", **_JIT)
def _project_task(real, J, first, m, n, k, xdd, mats, vecs):
    """``J_k P_{k-1}`` in the planes ``_JP_PREV`` and ``_JP_BAR`` (``P_0 = I``, then row by row of
    ``P_{k-1}``) and ``xdd_k`` in ``vecs[_XDD]``. Returns ``|J_k|_F``."""
    fro = 0.0
    for i in range(m):
        vecs[_XDD, i] = real[xdd + i]
        for t in range(n):
            fro += J[first + i, t] * J[first + i, t]
        for t in range(n):
            mats[_JP_PREV, i, t] = J[first + i, t] if k == 0 else 0.0
        for s in range(n if k > 0 else 0):
            c = J[first + i, s]
            for t in range(n):
                mats[_JP_PREV, i, t] += c * mats[_P, s, t]
        for t in range(n):
            mats[_JP_BAR, i, t] = mats[_JP_PREV, i, t]
    return np.sqrt(fro)


@njit(inline="always", **_JIT)
def _projection_pass(real, J, first, m, n, mats, vecs, drift, qr, rank, held, scale_atol):
    """A pass of the SNS projection equations (9): the command ``b + s a``, ``a = (J_k
    P_bar_k)^# xdd_k`` and ``b = qdd_tilde + (J_k P_bar_k)^# (-drift_k - J_k qdd_tilde)``,
    ``qdd_tilde = qdd_{k-1} + qdd_N_bar``, as the read line of Algorithm 2 in ``vecs[_A]``,
    ``vecs[_B]``; its command at ``s = 1`` in ``vecs[_QDD_BAR]`` and the enabled joints it takes out
    of the box, eq. (7), flagged in ``vecs[_CANDIDATE]``. The pseudoinverse is that of the QR
    (``qr``) or of the SVD of rank ``rank``; with ``held``, the disabled joints stay at their
    saturation. Returns the number of joints out of the box."""
    for t in range(n):
        vecs[_QDD_TILDE, t] = vecs[_QDD, t] + vecs[_QDD_N_BAR, t]
    for i in range(m):
        acc = -real[drift + i]
        for t in range(n):
            acc -= J[first + i, t] * vecs[_QDD_TILDE, t]
        vecs[_X_TASK, i] = acc
    if qr:  # (J_k P_bar_k)^# = Q^T R^{-T}
        _apply_qr_pinv(mats, m, n, vecs, _X_TASK, _B, _XDD, _A)
    else:
        _apply_svd_pinv(mats, rank, m, n, vecs)
    for t in range(n):  # (without branches, as Algorithm 2's loops)
        kept = held & (vecs[_ENABLED, t] == 0.0)
        vecs[_B, t] = (vecs[_QDD, t] + vecs[_QDD_N, t]) if kept else (vecs[_B, t] + vecs[_QDD_TILDE, t])
        vecs[_A, t] = 0.0 if kept else vecs[_A, t]
    _read_line(n, vecs, _A, _B, scale_atol)
    exceeding = 0
    for t in range(n):  # (without branches, as Algorithm 2's loops)
        q = vecs[_B, t] + vecs[_A, t]
        vecs[_QDD_BAR, t] = q
        exceeded = (q < vecs[_LOWER, t] - vecs[_LOWER_SLACK, t]) | (q > vecs[_UPPER, t] + vecs[_UPPER_SLACK, t])
        vecs[_CANDIDATE, t] = 1.0 if exceeded & (vecs[_ENABLED, t] != 0.0) else 0.0  # (7)
        exceeding += exceeded
    return exceeding


@njit(inline="always", **_JIT)
def _keep_best_pass(n, vecs, scale, s_star, scale_atol):
    """Algorithm 1's best scale ``s_k^*``: the pass's read line ``(a, b)`` is kept in
    ``vecs[_BEST_A]``, ``vecs[_BEST_B]`` when its ``scale`` gains more than ``SCALE_ATOL`` (less is a
    tie of round-off) and its command ``b + scale a`` lies in the box. Returns ``s_k^*``."""
    if scale > s_star + scale_atol:
        outside = 0
        for t in range(n):
            q = vecs[_B, t] + scale * vecs[_A, t]
            outside += (q < vecs[_LOWER, t] - vecs[_LOWER_SLACK, t]) | (q > vecs[_UPPER, t] + vecs[_UPPER_SLACK, t])
        if outside == 0:
            for t in range(n):
                vecs[_BEST_A, t] = vecs[_A, t]
                vecs[_BEST_B, t] = vecs[_B, t]
            return scale
    return s_star


@njit(inline="always", **_JIT)
def _enable_all(n, vecs):
    """Algorithm 1's start: every joint enabled (W = I), ``qdd_N = qdd_N_bar = 0``."""
    for t in range(n):
        vecs[_ENABLED, t] = 1.0
        vecs[_QDD_N, t] = 0.0
        vecs[_QDD_N_BAR, t] = 0.0


@njit(inline="always", **_JIT)
def _saturate_joint(vecs, index, sat, r, j):
    """Algorithm 1's saturation of the most critical joint j, the (r + 1)-th: disabled (W), its
    ``qdd_N`` the bound it reaches (eq. 9), listed in ``index[sat + r]``. Returns ``r + 1``."""
    vecs[_ENABLED, j] = 0.0
    at_upper = vecs[_QDD_BAR, j] > vecs[_UPPER, j]
    vecs[_AT_UPPER, j] = 1.0 if at_upper else 0.0
    vecs[_QDD_N, j] = (vecs[_UPPER, j] if at_upper else vecs[_LOWER, j]) - vecs[_QDD, j]
    index[sat + r] = j
    return r + 1


@njit(**_JIT)
def _release(J, first, m, n, mats, vecs, index, sat, i, r, rank_rtol, r_jj, projected):
    """The vertex step's release of the saturated joint i (:func:`_wrong_sign_joint`), one of the r
    of ``index[sat : sat + r]``: enabled again and counted in ``index[_INDEX_RELEASES]``; S, eqs.
    (9)-(10) and ``J_k P_bar_k`` are computed anew from the joints still saturated (releases are
    rare: no downdate). Returns ``(r - 1, r_jj, inv_fro2_S, remark_2, held, rank_S, projected)``:
    the saturated joints, Remark 2's state (``held`` when S has full rank) and the rank of S."""
    vecs[_ENABLED, i] = 1.0
    vecs[_QDD_N, i] = 0.0
    index[_INDEX_RELEASES] += 1
    kept = 0
    for c in range(r):
        if index[sat + c] != i:
            index[sat + kept] = index[sat + c]
            kept += 1
    r = kept
    inv_fro2_S = 0.0
    remark_2 = True
    for t in range(n):
        vecs[_QDD_N_BAR, t] = 0.0
    for c in range(r):
        if remark_2:
            r_jj, inv_fro2_S, remark_2 = _saturate_by_remark_2(mats, vecs, index[sat + c], c, n, rank_rtol, inv_fro2_S)
    if not remark_2:
        rank_S = _saturation_by_svd(J, first, m, n, r, rank_rtol, mats, vecs, index, sat)
        return r, r_jj, inv_fro2_S, False, rank_S == r, rank_S, projected
    for s in range(m):
        for t in range(n):
            mats[_JP_BAR, s, t] = mats[_JP_PREV, s, t]
    return r, r_jj, inv_fro2_S, True, True, r, 0


@njit(**_JIT)
def _refactor_qr(J, first, m, n, mats, vecs, projected, r, remark_2):
    """The QR of ``J_k P_bar_k`` computed anew (:func:`_qr_rows`), with ``remark_2`` the rows
    ``Q_S[projected:r]`` taken out of it first (:func:`_project_out_rows`). Returns ``(sigma_low,
    r_min, projected)``."""
    if remark_2:
        projected = _project_out_rows(J, first, m, n, mats, projected, r)
    sigma_low, r_min = _qr_rows(mats, _JP_BAR, m, n, _Q, _R, _R_INV, vecs, _V)
    return sigma_low, r_min, projected


@njit(**_JIT)
def _rank_by_svd(J, first, m, n, mats, tol, rank_rtol, projected, r, remark_2):
    """The rank of ``J_k P_bar_k`` by the SVD (:func:`_svd_pinv`, its pseudoinverse in the planes
    ``_Q``, ``_C``) where the bounds of the QR do not decide, for the cut-off ``tol`` (computed when
    negative, ``SNS_RANK_RTOL max(1, |J_k|)``). Returns ``(rank, tol, projected)``."""
    if tol < 0.0:
        tol = rank_rtol * max(1.0, _spectral_norm(J, first, m, n, mats))
    if remark_2:
        projected = _project_out_rows(J, first, m, n, mats, projected, r)
    rank, _ = _svd_pinv(mats, _JP_BAR, m, n, tol, _Q, _C)
    return rank, tol, projected


@njit(**_JIT)
def _task_level(real, J, index, mats, vecs, k, project):
    """The k-th loop of Algorithm 3 (Algorithm 1 for k = 1), as
    :func:`~sns_vs_qp.methods.sns.reference.sns_task_level`, from ``qdd_{k-1}`` and ``P_{k-1}``.

    Returns ``(s_k, passes, rank(J_k P_{k-1}))``; the command is left in ``vecs[_QDD_K]`` when
    ``s_k > 0``. With ``project``, ``mats[_P_NEXT]`` receives ``P_k`` of eq. (3). The options of
    ``index`` (:meth:`Workspace.set_options`) say whether the vertex step of ``sns-optimal`` runs
    where the rank is lost after the best pass (:func:`_wrong_sign_joint`, :func:`_release`) and
    cap the passes.
    """
    n, sat = index[_INDEX_N], _saturated_slot(index)
    first, m, xdd, drift = _level_rows(index, k)
    optimal, max_passes = index[_INDEX_OPTIMAL] != 0, index[_INDEX_MAX_PASSES]
    rank_rtol, scale_atol = real[_REAL_SNS_RANK_RTOL], real[_REAL_SCALE_ATOL]

    # |J_k| enters the rank cut-off; |J_k|_F / sqrt(m) <= |J_k| <= |J_k|_F bound it, the
    # exact value is computed only when a decision falls between the two
    fro = _project_task(real, J, first, m, n, k, xdd, mats, vecs)
    tol_high = rank_rtol * max(1.0, fro)
    tol_low = rank_rtol * max(1.0, fro / np.sqrt(m))
    tol = -1.0

    sigma_low, _ = _qr_rows(mats, _JP_PREV, m, n, _Q, _R, _R_INV, vecs, _V)
    qr = sigma_low > tol_high  # the planes _Q, _R hold the QR of J_k P_bar_k (not an SVD)
    if qr:
        rank0 = m
    else:
        tol = rank_rtol * max(1.0, _spectral_norm(J, first, m, n, mats))
        rank0, _ = _svd_pinv(mats, _JP_PREV, m, n, tol, _Q, _C)
    rank = rank0
    if project:
        _remove_row_space(mats, _P, _Q, rank0, n, _P_NEXT)  # eq. (3)
    s_low, s_high = _followed_scales(real, J, first, m, n, mats, vecs, xdd, drift, rank0)
    if s_low > s_high:  # the direction rule: the level is not executed
        return 0.0, 0, rank0

    _enable_all(n, vecs)
    r = 0
    inv_fro2_S = 0.0
    remark_2 = True  # the saturated rows of P_{k-1} are independent: S^T = Q_S R_S holds
    held = False  # S has full rank: eq. (9) holds the disabled joints at their saturation
    rank_S = 0
    s_star = 0.0
    r_jj = 1.0  # R_S[r - 1, r - 1] of the last saturation
    projected = 0  # the rows of Q_S taken out of mats[_JP_BAR] (:func:`_project_out_rows`)
    passes = 0
    while passes < max_passes:
        passes += 1
        exceeding = _projection_pass(real, J, first, m, n, mats, vecs, drift, qr, rank, held, scale_atol)
        if exceeding == 0 and s_low <= 1.0 <= s_high:
            for t in range(n):
                vecs[_QDD_K, t] = vecs[_QDD_BAR, t]
            return 1.0, passes, rank0
        scale, j = _task_scaling_factor(n, vecs, _A, _B, _CANDIDATE, scale_atol, s_low, s_high)
        s_star = _keep_best_pass(n, vecs, scale, s_star, scale_atol)
        if j < 0:
            break
        r = _saturate_joint(vecs, index, sat, r, j)
        if remark_2:  # eqs. (9)-(10) by Remark 2: one more column of S^T = Q_S R_S
            r_jj, inv_fro2_S, remark_2 = _saturate_by_remark_2(mats, vecs, j, r - 1, n, rank_rtol, inv_fro2_S)
            held = remark_2
            rank_S = r
        if not remark_2:
            rank_S = _saturation_by_svd(J, first, m, n, r, rank_rtol, mats, vecs, index, sat)
            held = rank_S == r
            qr = False  # J_k P_bar_k is recomputed from J_k P_{k-1}: factor it again
        # the rank test stays written here, its rare steps compiled on their own (docs/speed.md)
        while True:  # the rank test; where it fails at a vertex after a best pass, the vertex step
            lost = False  # rank(J_k P_bar_k) < rank(J_k P_{k-1}) ends the level
            by_svd = True
            if rank0 == m:
                if qr:  # J_k P_bar_k lost the rank one (J_k q) q^T of the new row q of Q_S
                    sigma_low, r_min = _qr_remove_direction(mats, m, n, vecs, r - 1, j, r_jj, sigma_low, tol_high)
                else:
                    sigma_low, r_min, projected = _refactor_qr(J, first, m, n, mats, vecs, projected, r, remark_2)
                qr = True
                if sigma_low > tol_high:
                    rank = m
                    by_svd = False
                elif r_min <= tol_low:
                    lost = True
                    by_svd = False
            if by_svd or (lost and optimal):  # (the vertex step reads the pseudoinverse of the rank rule)
                rank, tol, projected = _rank_by_svd(J, first, m, n, mats, tol, rank_rtol, projected, r, remark_2)
                qr = False
                lost = rank < rank0
            if not (lost and optimal and 0.0 < scale and scale >= s_star - scale_atol):
                break
            i = _wrong_sign_joint(real, J, first, m, n, mats, vecs, index, sat, r, rank, remark_2, rank_S)
            if i < 0:
                break
            r, r_jj, inv_fro2_S, remark_2, held, rank_S, projected = _release(
                J, first, m, n, mats, vecs, index, sat, i, r, rank_rtol, r_jj, projected
            )
            qr = False
        if lost:  # Algorithm 1 stops: the best command so far
            break
    if s_star > 0.0:  # s_k^* >= 0: the best command of the passes
        for t in range(n):
            vecs[_QDD_K, t] = vecs[_BEST_B, t] + s_star * vecs[_BEST_A, t]
    return s_star, passes, rank0


@njit(**_JIT)
def _configuration_space_level(real, index, mats, vecs, k, project, free):
    """Algorithm 4, as :func:`~sns_vs_qp.methods.sns.reference.sns_configuration_space_level`, from
    ``qdd_{k-1}`` and ``P_{k-1}`` of rank ``free``.

    Returns ``s_k``; the command is left in ``vecs[_QDD_K]`` when ``s_k > 0``. With
    ``project``, ``mats[_P_NEXT]`` receives ``P_k`` of eq. (3) for ``J_k = I``.
    """
    n = index[_INDEX_N]
    _, _, xdd, drift = _level_rows(index, k)
    sat = _saturated_slot(index)
    rank_rtol, scale_atol = real[_REAL_SNS_RANK_RTOL], real[_REAL_SCALE_ATOL]

    # W_CS: every joint that the levels above left at a bound is disabled
    r = 0
    inv_fro2_S = 0.0
    remark_2 = True
    for i in range(n):
        q = vecs[_QDD, i]
        lower, upper = vecs[_LOWER, i], vecs[_UPPER, i]
        lower_slack, upper_slack = vecs[_LOWER_SLACK, i], vecs[_UPPER_SLACK, i]
        inside = q >= lower - lower_slack and q <= upper + upper_slack
        if not (inside and (q <= lower + lower_slack or q >= upper - upper_slack)):
            continue
        index[sat + r] = i
        if remark_2:
            _, inv_fro2_S, remark_2 = _factor_saturated_row(mats, vecs, i, r, n, rank_rtol, inv_fro2_S)
        r += 1
    rank_S = r
    dropped = 0.0
    if not remark_2:
        for c in range(r):
            for t in range(n):
                mats[_S_ROWS, c, t] = mats[_P, index[sat + c], t]
        rank_S, dropped = _svd_pinv(mats, _S_ROWS, r, n, rank_rtol, _Q_S, _C_S)

    # a = P_bar_CS xdd, b = qdd_{k-1} - P_bar_CS drift, P_bar_CS = P_{k-1} - Q_S Q_S^T (eq. 10)
    for c in range(rank_S):
        x, y = 0.0, 0.0
        for t in range(n):
            x += mats[_Q_S, c, t] * real[xdd + t]
            y += mats[_Q_S, c, t] * real[drift + t]
        vecs[_X_TASK, c] = x
        vecs[_V, c] = y
    for s in range(n):  # P_bar_CS drift in _B, then b
        acc_a = 0.0
        acc_b = 0.0
        for t in range(n):
            acc_a += mats[_P, s, t] * real[xdd + t]
            acc_b += mats[_P, s, t] * real[drift + t]
        vecs[_A, s] = acc_a
        vecs[_B, s] = acc_b
    for c in range(rank_S):
        for s in range(n):
            vecs[_A, s] -= mats[_Q_S, c, s] * vecs[_X_TASK, c]
            vecs[_B, s] -= mats[_Q_S, c, s] * vecs[_V, c]
    for s in range(n):
        vecs[_B, s] = vecs[_QDD, s] - vecs[_B, s]
    xdd_norm = 0.0
    drift_norm = 0.0
    for t in range(n):
        xdd_norm += real[xdd + t] * real[xdd + t]
        drift_norm += real[drift + t] * real[drift + t]
    box_atol = real[_REAL_BOX_ATOL]
    if dropped * (np.sqrt(xdd_norm) + np.sqrt(drift_norm)) <= box_atol:  # eq. (10) keeps them where they are
        for c in range(r):
            vecs[_A, index[sat + c]] = 0.0
            vecs[_B, index[sat + c]] = vecs[_QDD, index[sat + c]]
    if rank_S >= free:  # the saturated rows span range(P_{k-1}): P_bar_CS = 0
        for t in range(n):
            vecs[_A, t] = 0.0
            vecs[_B, t] = vecs[_QDD, t]
    _read_line(n, vecs, _A, _B, scale_atol)
    scale, _ = _task_scaling_factor(n, vecs, _A, _B, -1, scale_atol, -np.inf, np.inf)

    if project:  # eq. (3) with J_k = I: J_k P_{k-1} = P_{k-1}, |J_k| = 1
        sigma_low, _ = _qr_rows(mats, _P, n, n, _Q, _R, _R_INV, vecs, _V)
        rank = n if sigma_low > rank_rtol else _svd_pinv(mats, _P, n, n, rank_rtol, _Q, _C)[0]
        _remove_row_space(mats, _P, _Q, rank, n, _P_NEXT)
    if scale <= 0.0:
        return 0.0
    for t in range(n):
        vecs[_QDD_K, t] = vecs[_B, t] + scale * vecs[_A, t]
    return scale


@njit(**_JIT)
def _values_ok(real, J, index):
    """Whether the problem's numbers in ``real`` and ``J`` are finite and at most
    VALUE_LIMIT in size, and ``lower <= upper`` (the checks of :class:`~sns_vs_qp.problem.Problem`)."""
    n, limit = index[_INDEX_N], real[_REAL_VALUE_LIMIT]
    for i in range(_REAL_BOX, _scales_slot(index)):
        if not abs(real[i]) <= limit:
            return False
    for s in range(index[_INDEX_ROWS + index[_INDEX_LEVELS]]):
        for t in range(n):
            if not abs(J[s, t]) <= limit:
                return False
    for i in range(n):
        if real[_REAL_BOX + i] > real[_REAL_BOX + n + i]:
            return False
    return True


@njit(**_JIT)
def _sns_kernel(real, index, mats):
    """Algorithm 3 over the whole stack, as :func:`~sns_vs_qp.methods.sns.reference.sns_solve`,
    on the arrays of a :class:`Workspace`. Writes the command after each level to the plane
    ``_LEVEL_QDD`` of ``mats`` (l rows), the last one ``qdd_SNS``, and the scales to ``real``;
    returns the iterations, and leaves the joints the vertex step enabled again in
    ``index[_INDEX_RELEASES]``; returns -1, and solves nothing, when the numbers fail
    :func:`_values_ok`."""
    n, levels = index[_INDEX_N], index[_INDEX_LEVELS]
    J, vecs, level_qdd, scales = mats[_JACOBIANS], mats[_MATS], mats[_LEVEL_QDD], real[_scales_slot(index) :]
    if not _values_ok(real, J, index):
        return -1
    box_atol, box_rtol = real[_REAL_BOX_ATOL], real[_REAL_BOX_RTOL]
    index[_INDEX_RELEASES] = 0
    for i in range(n):  # the box, and box_slack of sns_vs_qp.tolerances
        lower, upper = real[_REAL_BOX + i], real[_REAL_BOX + n + i]
        vecs[_LOWER, i], vecs[_UPPER, i] = lower, upper
        vecs[_LOWER_SLACK, i] = box_atol + box_rtol * abs(lower)
        vecs[_UPPER_SLACK, i] = box_atol + box_rtol * abs(upper)
    for s in range(n):
        vecs[_QDD, s] = 0.0
        for t in range(n):
            mats[_P, s, t] = 1.0 if s == t else 0.0
    iterations = 0
    free = n  # rank P_{k-1}
    for k in range(levels):
        project = k < levels - 1  # P_k of eq. (3) serves only the levels below
        if _is_configuration_space(index, k):
            scale = _configuration_space_level(real, index, mats, vecs, k, project, free)
            iterations += 1
            free = 0  # P_k of eq. (3) for J_k = I
        else:
            scale, passes, rank = _task_level(real, J, index, mats, vecs, k, project)
            iterations += passes
            free -= rank
        scales[k] = scale
        if scale > 0.0 and not _keeps_levels(real, J, index, vecs, scales, k):
            scale = scales[k] = 0.0  # the priority guard: the step would change a level above
        if scale > 0.0:
            for t in range(n):
                vecs[_QDD, t] = vecs[_QDD_K, t]
        elif k == 0:  # the point of the box nearest to 0
            for t in range(n):
                vecs[_QDD, t] = min(max(vecs[_QDD, t], vecs[_LOWER, t]), vecs[_UPPER, t])
        for t in range(n):
            level_qdd[k, t] = vecs[_QDD, t]
        if project:
            for s in range(n):
                for t in range(n):
                    mats[_P, s, t] = mats[_P_NEXT, s, t]
    return iterations


# --------------------------------------------------------------------------- the work space
class Workspace:
    """The kernel's arrays for one shape of problem: ``n`` joints, levels of ``sizes`` rows,
    ``flags`` the configuration-space ones (``is_configuration_space`` of :class:`~sns_vs_qp.problem.Task`).

    ``real`` holds the tolerances (slots ``_REAL_*``), then from ``_REAL_BOX`` lower, upper,
    ``xdd_1, ..., xdd_l``, ``drift_1, ..., drift_l`` and the scales the kernel writes
    (``scales``); ``index`` holds ``n``, ``l``, the options (:meth:`set_options`) and the count of
    joints the vertex step enabled again, which the kernel writes (slots ``_INDEX_*``), then
    from ``_INDEX_ROWS`` the row offsets of the levels in J (l + 1), the configuration-space
    flags (l) and n integers of work space (the saturated joints); ``mats`` the work matrices,
    the work vectors, the task Jacobians stacked (``J``, ``(sum m_k, n)``) and the command after
    each level that the kernel writes (``level_qdd``). :meth:`load` copies a problem's numbers
    in; the kernel overwrites every work entry before it reads it, so that one work space serves
    every problem of its shape. Entry points (the compiled ones included) are called with
    ``real``, ``index`` and ``mats``, whose types (float64 and int64, C-contiguous) fix the
    kernel's one signature.
    """

    def __init__(self, n: int, sizes: tuple[int, ...], flags: tuple[bool, ...]) -> None:
        levels, rows = len(sizes), int(sum(sizes))
        offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        self.n, self.levels = n, levels
        self.index = np.zeros(_INDEX_ROWS + 2 * levels + 1 + n, dtype=np.int64)
        self.index[_INDEX_N], self.index[_INDEX_LEVELS] = n, levels
        self.index[_INDEX_ROWS : _INDEX_ROWS + levels + 1] = offsets
        self.index[_INDEX_ROWS + levels + 1 : _INDEX_ROWS + 2 * levels + 1] = flags
        self.real = np.zeros(_REAL_BOX + 2 * n + 2 * rows + levels)
        self.real[_REAL_SNS_RANK_RTOL], self.real[_REAL_SCALE_ATOL] = SNS_RANK_RTOL, SCALE_ATOL
        self.real[_REAL_BOX_ATOL], self.real[_REAL_BOX_RTOL] = BOX_ATOL, BOX_RTOL
        self.real[_REAL_DIRECTION_RTOL], self.real[_REAL_PRIORITY_RTOL] = DIRECTION_RTOL, PRIORITY_RTOL
        self.real[_REAL_RANK_RTOL], self.real[_REAL_MULTIPLIER_RTOL] = RANK_RTOL, MULTIPLIER_RTOL
        self.real[_REAL_VALUE_LIMIT] = VALUE_LIMIT
        self.set_options(False, default_max_passes(n, False))
        self.mats = np.zeros((_LEVEL_QDD + 1, max(n, _VECS, rows, levels), n))
        self.J = self.mats[_JACOBIANS, :rows]
        xdd, drift, scales = _REAL_BOX + 2 * n, _REAL_BOX + 2 * n + rows, _REAL_BOX + 2 * n + 2 * rows
        #: The kernel's answers: the command after each level and the scales (copied by the caller).
        self.level_qdd, self.scales = self.mats[_LEVEL_QDD, :levels], self.real[scales:]
        self.lower, self.upper = self.real[_REAL_BOX : _REAL_BOX + n], self.real[_REAL_BOX + n : _REAL_BOX + 2 * n]
        self.views = [
            (self.J[a:b], self.real[xdd + a : xdd + b], self.real[drift + a : drift + b])
            for a, b in zip(offsets[:-1].tolist(), offsets[1:].tolist())
        ]
        for (J, _, _), flag in zip(self.views, flags):
            if flag:  # J = I of a configuration-space level (eq. 11), once for all
                J[...] = np.eye(n)

    def load(self, problem) -> None:
        """Copy the numbers of ``problem`` (of this work space's shape) in; the J of a
        configuration-space level is not copied (it holds I)."""
        self.lower[...] = problem.lower
        self.upper[...] = problem.upper
        for (J, xdd, drift), task in zip(self.views, problem.tasks):
            if not task.is_configuration_space:
                J[...] = task.J
            xdd[...] = task.xdd
            drift[...] = task.drift

    def set_options(self, optimal: bool, max_passes: int) -> None:
        """The vertex step of ``sns-optimal`` on or off, and the cap on the passes of a task level."""
        self.index[_INDEX_OPTIMAL] = optimal
        self.index[_INDEX_MAX_PASSES] = max_passes

    @property
    def releases(self) -> int:
        """The joints the vertex step enabled again in the last solve."""
        return int(self.index[_INDEX_RELEASES])

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(real, index, mats)``, the kernel's arguments."""
        return self.real, self.index, self.mats


def entry_point():
    """Compile the kernel, or load it from numba's cache, and return the compiled entry point
    of its one signature (float64 and int64 C-contiguous arrays), which unboxes the three
    arrays and runs the kernel without the dispatcher's per-call work (a type code per
    argument, a look-up of the signature). Under ``NUMBA_DISABLE_JIT=1`` the kernel is plain
    Python and is returned as it is."""
    small = Workspace(2, (1,), (False,))
    small.lower[...], small.upper[...] = -1.0, 1.0
    small.J[0] = 1.0
    _sns_kernel(*small.arrays())
    overloads = getattr(_sns_kernel, "overloads", None)
    if overloads is None:  # NUMBA_DISABLE_JIT=1
        return _sns_kernel
    return overloads[_sns_kernel.signatures[0]].entry_point
