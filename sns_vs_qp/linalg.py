"""Pseudoinverse and rank from one SVD, and the null-space projector's update.

:func:`pinv_rank` is the rank rule of the SNS family (``SNS_RANK_RTOL``; docs/methods.md,
*The rank rule*); :func:`null_space_update` is eq. (3).
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np

from .tolerances import SNS_RANK_RTOL


class Pseudoinverse(NamedTuple):
    """What :func:`pinv_rank` gives."""

    pinv: np.ndarray  #: ``A^#``, the kept singular values inverted
    rank: int  #: how many singular values are kept
    dropped: float  #: the largest singular value treated as zero; 0.0 when none is
    range_basis: np.ndarray  #: orthonormal basis of ``range(A)`` (the kept left singular vectors), (m, rank)


def pinv_rank(A: np.ndarray, reference_norm: float = 1.0) -> Pseudoinverse:
    """The pseudoinverse of ``A`` under the rank rule, its rank and what it dropped.

    Singular values at or below ``SNS_RANK_RTOL * max(1, reference_norm)`` are treated as zero
    (not inverted, not counted); ``dropped`` is the largest of them.

    Parameters
    ----------
    A : numpy.ndarray
        (m, n) the matrix, ``J_k P`` or ``(I - W) P``.
    reference_norm : float
        The spectral norm of the unprojected matrix ``A`` comes from (``|J_k|`` for ``A = J_k
        P``), so that a projection that kills a direction is seen as rank loss whatever the
        scale of ``J_k``.

    Returns
    -------
    Pseudoinverse
        ``(A^#, rank A, dropped, range_basis)``.
    """
    if A.size == 0:
        return Pseudoinverse(np.zeros(A.T.shape), 0, 0.0, np.zeros((A.shape[0], 0)))
    U, sigma, Vt = svd(A, full_matrices=False)
    keep = sigma > SNS_RANK_RTOL * max(1.0, reference_norm)
    rank = int(np.count_nonzero(keep))
    A_pinv = (Vt[:rank].T / sigma[:rank]) @ U[:, :rank].T
    return Pseudoinverse(A_pinv, rank, float(sigma[rank]) if rank < len(sigma) else 0.0, U[:, :rank])


def spectral_norm(A: np.ndarray) -> float:
    """``|A|_2``, the largest singular value (:func:`svd`'s, without the vectors)."""
    if A.size == 0:
        return 0.0
    return float(svd(A, compute_uv=False)[1][0])


def null_space_update(P: np.ndarray, JP: np.ndarray, JP_pinv: np.ndarray) -> np.ndarray:
    """Eq. (3): ``P_k = P_{k-1} - (J_k P_{k-1})^# J_k P_{k-1}``."""
    return P - JP_pinv @ JP


@functools.cache
def load_lapack():
    """``scipy.linalg.lapack``, imported once (not with the package): the ``prepare`` of the
    methods that factorise with it, which :func:`~sns_vs_qp.methods.registry.solve` runs
    before their first call (docs/methods.md, *A method of your own (plug-in)*)."""
    from scipy.linalg import lapack

    return lapack


def svd(A: np.ndarray, full_matrices: bool = True, compute_uv: bool = True) -> tuple[np.ndarray, ...]:
    """``U, sigma, Vt`` with ``A = U diag(sigma) Vt``: LAPACK's ``gesdd`` called through
    ``scipy.linalg.lapack``, which numpy's ``svd`` also calls, without numpy's wrapper (the
    same numbers, without the wrapper's cost on small matrices).
    ``U`` and ``Vt`` are empty without ``compute_uv``. Raises ``np.linalg.LinAlgError`` when it
    does not converge, as numpy's does."""
    U, sigma, Vt, info = load_lapack().dgesdd(A, compute_uv=int(compute_uv), full_matrices=int(full_matrices))
    if info != 0:
        raise np.linalg.LinAlgError(f"SVD did not converge (gesdd info {info})")
    return U, sigma, Vt


def orthogonal_complement(A: np.ndarray) -> np.ndarray:
    """An orthonormal basis (n, n - m) of the null space of ``A`` (m, n), ``m < n``, whose
    rows are independent: the last ``n - m`` columns of the full ``Q`` of the QR
    factorisation ``A^T = Q R`` (LAPACK's ``geqrf`` and ``orgqr``, without numpy's
    ``qr`` wrapper). The caller has proved the rows
    independent; the null space is then the one the SVD would give, in another basis."""
    lapack = load_lapack()
    m, n = A.shape
    qr, tau, _, info = lapack.dgeqrf(A.T)
    square = np.zeros((n, n), order="F")  # LAPACK's order: orgqr works in it, no copy
    square[:, :m] = qr
    Q, _, info_q = lapack.dorgqr(square, tau, overwrite_a=1)
    if info != 0 or info_q != 0:
        raise np.linalg.LinAlgError(f"QR failed (geqrf info {info}, orgqr info {info_q})")
    return Q[:, m:]
