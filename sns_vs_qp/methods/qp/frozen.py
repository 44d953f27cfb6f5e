"""The levels done so far in a QP hierarchy: the command after them and their null space.

After level k its Jacobian joins those above, whether it was executed or not, and the
levels below move the command only in the null space of them all (docs/qp.md, *The level
loop*): an executed level keeps the value its command gives it, a level not executed keeps
``J_k qdd`` at its value at the command after level ``k - 1``. A level also freezes the
joints its solution pins at a bound (:func:`pinned_joints`).
"""

from __future__ import annotations

import numpy as np

from ...linalg import orthogonal_complement, svd
from ...tolerances import QP_PINNED_MULTIPLIER, QP_RANK_RTOL, RANK_RTOL
from .backends import BackendResult
from .presolve import proved_independent
from .unit_size import UnitProblem, nearest_to_zero


class Frozen:
    """The levels done so far: the command after them ``x`` (in the box), ``Z``, an
    orthonormal basis of the null space of their Jacobians (None while it is the identity),
    and ``moves``, the free joints that null space moves (``|Z_i| > RANK_RTOL``; None when
    it moves every one). Rows proved independent (:func:`~sns_vs_qp.methods.qp.presolve.proved_independent`) leave the
    null space of the QR factorisation, the others that of the SVD at QP_RANK_RTOL.
    ``contiguous``: ``Z`` is C or F contiguous (not the SVD's rows of ``V^T``), so that its
    products go through ``ndarray.dot``, BLAS as ``@`` is (the same numbers), at less overhead."""

    def __init__(self, unit: UnitProblem) -> None:
        self.unit = unit
        self.x = nearest_to_zero(unit)
        self.Z: np.ndarray | None = None
        self.contiguous = True
        self.moves: np.ndarray | None = None  # None while every free joint moves
        self.projection = 0.0

    @property
    def dimension(self) -> int:
        """Number of free directions left."""
        return self.unit.size if self.Z is None else self.Z.shape[1]

    def move(self, x: np.ndarray) -> None:
        """The command after a level: ``x`` projected into the box, the move recorded."""
        self.x, move = self.unit.into_box(x)
        self.projection = max(self.projection, move)

    def freeze(self, J: np.ndarray) -> None:
        """Keep ``J x`` at its value: the null space loses the directions ``J`` sees (rank
        with QP_RANK_RTOL, unit size, the presolve's cut: a direction seen below it moves
        ``J x`` by less than the backends' accuracy, and freezing it would make the levels
        below depend on where in it the command after this level happens to lie, which the
        level leaves undetermined: a task whose ``J`` is 1e-9, hard-125)."""
        JZ = J if self.Z is None else J @ self.Z
        if JZ.size == 0:
            return
        if len(JZ) < JZ.shape[1] and proved_independent(JZ.dot(JZ.T)):  # full row rank, the usual case
            null = orthogonal_complement(JZ)
        else:
            _, sigma, Vt = svd(JZ)
            cut = QP_RANK_RTOL * max(1.0, float(sigma[0]))
            rank = int(np.count_nonzero(sigma > cut))
            null = Vt[rank:].T
        self.Z = null if self.Z is None else self.Z @ null
        self.contiguous = bool(self.Z.flags.forc)
        moves = np.einsum("ij,ij->i", self.Z, self.Z) > RANK_RTOL**2
        self.moves = None if all(moves.tolist()) else moves

    def to_u(self, x: np.ndarray) -> np.ndarray:
        """The step ``u`` with ``x_{k-1} + Z u`` nearest to ``x``."""
        step = x - self.x
        return step if self.Z is None else self.Z.T @ step

    def to_x(self, u: np.ndarray) -> np.ndarray:
        """The command ``x_{k-1} + Z u`` (``u`` contiguous)."""
        if self.Z is None:
            return self.x + u
        return self.x + (self.Z.dot(u) if self.contiguous else self.Z @ u)



def pinned_joints(result: BackendResult, frozen: Frozen) -> np.ndarray | None:
    """The free joints a level's solution pins at a bound: those whose bound has a
    multiplier above QP_PINNED_MULTIPLIER (unit size). By complementary slackness such a
    joint is at that bound in every optimal command of the level, so freezing it changes
    no level below; it takes from them the box rows that meet at the command with no room
    between them, on which backends decide feasibility by round-off. None when the backend
    gave no multipliers."""
    if frozen.Z is None:
        return None if result.z_box is None else np.abs(result.z_box[: frozen.unit.size]) > QP_PINNED_MULTIPLIER
    if result.z is None or result.z.size == 0:
        return None
    if frozen.moves is None:
        return np.abs(result.z) > QP_PINNED_MULTIPLIER
    pinned = np.zeros(frozen.unit.size, dtype=bool)
    pinned[frozen.moves] = np.abs(result.z) > QP_PINNED_MULTIPLIER
    return pinned

