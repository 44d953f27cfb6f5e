"""Acceleration boxes from torque limits (Sect. IV-A): the paper's, and a guaranteed one.

With symmetric torque limits ``|tau_i| <= T_max,i`` and ``tau = M(q) qdd + n(q, qdot)``, the
accelerations the robot can realise form the polytope ::

    P = {qdd : -T_max <= M qdd + n <= T_max},

centrally symmetric about ``c0 = -M^{-1} n``. :func:`paper_torque_box` is the paper's box,
exact only for a diagonal ``M`` (with the full inertia matrix of a real arm a command inside
it can ask for more torque than ``T_max``); :func:`guaranteed_torque_box` is a box inside
``P``. Both return ``(a_min, a_max)`` for :func:`~sns_vs_qp.bounds.shape_bounds`, which
intersects them with eqs. (5)-(6) (docs/robots.md, *The torque-shaped boxes*).
"""

from __future__ import annotations

import numpy as np


def paper_torque_box(M: np.ndarray, n: np.ndarray, T_max: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The paper's torque-shaped box of Sect. IV-A, sorted per component (an approximation).

    ``A_min = -M^{-1}(T_max + n)`` and ``A_max = M^{-1}(T_max - n)``; where a component has
    ``A_min > A_max`` the two are swapped. Its centre is ``c0 = -M^{-1} n`` and its half-width
    ``|M^{-1} T_max|``. The two corners ``M^{-1}(+-T_max - n)`` need exactly ``+-T_max``; the other
    corners of the box need more than ``T_max`` at some joint unless ``M`` is diagonal (see
    :func:`worst_case_torque`).

    Parameters
    ----------
    M : (n, n) inertia matrix ``M(q)``.
    n : (n,) centrifugal, Coriolis and gravity torques ``n(q, qdot)``.
    T_max : (n,) torque limits.

    Returns
    -------
    a_min, a_max : (n,) arrays, ``a_min <= a_max``.
    """
    A = np.linalg.solve(M, np.column_stack([-(T_max + n), T_max - n]))
    return np.minimum(A[:, 0], A[:, 1]), np.maximum(A[:, 0], A[:, 1])


def guaranteed_torque_box(M: np.ndarray, n: np.ndarray, T_max: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A box of accelerations that all respect the torque limits: ``|M qdd + n| <= T_max``.

    Construction: the largest box of the shape ``w_j = T_max,j / M_jj`` (the half-widths the
    paper's box would have with ``M`` reduced to its diagonal) inscribed in the torque
    polytope ``P``. The box ``c +- t w`` lies in ``P`` iff, for every joint i,
    ``|M_i c + n_i| + t (|M| w)_i <= T_max,i`` (the worst corner, see
    :func:`worst_case_torque`). ``P`` is symmetric about ``c0 = -M^{-1} n``, so the centre
    ``c0`` is optimal and the linear program ``max t`` has the closed form ::

        t = min_i T_max,i / (|M| w)_i,       box = c0 -+ t w.

    Since ``(|M| w)_i >= M_ii w_i = T_max,i``, ``t <= 1``, with equality (and the paper's box)
    when ``M`` is diagonal.

    Parameters
    ----------
    M : (n, n) inertia matrix ``M(q)`` (symmetric positive definite).
    n : (n,) centrifugal, Coriolis and gravity torques ``n(q, qdot)``.
    T_max : (n,) torque limits.

    Returns
    -------
    a_min, a_max : (n,) arrays.
    """
    c0 = np.linalg.solve(M, -n)
    w = T_max / np.diag(M)
    t = np.min(T_max / (np.abs(M) @ w))
    return c0 - t * w, c0 + t * w


def worst_case_torque(M: np.ndarray, n: np.ndarray, a_min: np.ndarray, a_max: np.ndarray) -> np.ndarray:
    """``max |M qdd + n|_i`` over the box ``a_min <= qdd <= a_max``, per joint i.

    With centre ``c = (a_min + a_max)/2`` and half-width ``r = (a_max - a_min)/2`` the torque
    of joint i is largest at a corner: ``|M_i c + n_i| + (|M| r)_i``.

    Returns
    -------
    (n,) array of torques [N m]; the box respects the limits iff it is ``<= T_max``.
    """
    c = 0.5 * (a_min + a_max)
    r = 0.5 * (a_max - a_min)
    return np.abs(M @ c + n) + np.abs(M) @ r
