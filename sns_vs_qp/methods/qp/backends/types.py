"""The types every backend shares: the level QP, a backend's row of the table, a solve's result.

A level QP (:class:`LevelQP`) is ::

    minimize    1/2 x^T P x + q^T x
    subject to  A x = b,   c_lower <= C x <= c_upper,   G x <= h,   lb <= x <= ub.
"""

from __future__ import annotations

import functools
import importlib
import math
import types
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import qpsolvers


@dataclass(frozen=True)
class Backend:
    """How one backend is called.

    Attributes
    ----------
    name : the qpsolvers name.
    accuracy : the options that set its accuracy, in its own names.
    sparse : True when it is given ``scipy.sparse`` CSC matrices, False for dense numpy (the
        docs' backend table).
    time_limit_option : the name of its wall-clock limit [s], or None when it has none.
    warm_start : True when it is passed a primal initial guess.
    raw_status : reads the backend's own status from a ``qpsolvers.Solution``; None for a
        backend called directly.
    infeasible : the raw statuses that mean "primal infeasible".
    fixed : other options passed on every call (not accuracy): iteration caps, errors.
    direct : ``direct(backend, qp, time_limit, initvals) -> BackendResult``, the backend's
        own API called instead of qpsolvers (all but piqp), or None; a backend that keeps
        its object between samples also takes ``kept`` (:class:`Kept`).
    keeps : True when ``direct`` takes ``kept`` (osqp).
    active_set : True for an exact active set (quadprog, DAQP), whose answer is the optimum
        on its active set already; the others' answers are polished (qp/polish.py).
    """

    name: str
    accuracy: dict
    sparse: bool
    time_limit_option: str | None
    warm_start: bool
    raw_status: Callable[[qpsolvers.Solution], str] | None
    infeasible: frozenset
    fixed: dict = field(default_factory=dict)
    direct: Callable[..., BackendResult] | None = None
    active_set: bool = False
    keeps: bool = False

    def options(self, time_limit: float) -> dict:
        """The options of one call in the backend's own names: ``fixed``, ``accuracy`` and
        ``time_limit`` [s] under ``time_limit_option`` where it has one."""
        options = {**self.fixed, **self.accuracy}
        if self.time_limit_option is not None:
            options[self.time_limit_option] = time_limit
        return options



@dataclass
class LevelQP:
    """One level QP, dense numpy; absent constraints are None.

    ``C x`` in ``[c_lower, c_upper]`` are two-sided rows with finite sides, ``G x <= h``
    one-sided rows (a problem's rows, docs/qp.md); the bounds ``lb``, ``ub`` may be
    infinite. ``infeasible`` is set when the equality rows were proved
    inconsistent before any backend is called (presolve.independent_equalities);
    :func:`~sns_vs_qp.methods.qp.backends.table.solve_level_qp` then calls none.
    """

    P: np.ndarray
    q: np.ndarray
    A: np.ndarray | None
    b: np.ndarray | None
    C: np.ndarray | None
    c_lower: np.ndarray | None
    c_upper: np.ndarray | None
    lb: np.ndarray
    ub: np.ndarray
    G: np.ndarray | None = None
    h: np.ndarray | None = None
    infeasible: bool = False

    @property
    def equalities(self) -> int:
        """Number of rows of ``A``."""
        return 0 if self.A is None else len(self.A)

    @property
    def rows(self) -> int:
        """Number of two-sided rows ``C``."""
        return 0 if self.C is None else len(self.C)

    @property
    def one_sided_rows(self) -> int:
        """Number of one-sided rows ``G``."""
        return 0 if self.G is None else len(self.G)

    def one_sided(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Every row as ``G' x <= h'``: ``G' = [C; -C; G]``, ``h' = [c_upper; -c_lower; h]``."""
        parts = []
        if self.C is not None:
            assert self.c_lower is not None and self.c_upper is not None  # given with C
            parts = [(self.C, self.c_upper), (-self.C, -self.c_lower)]
        if self.G is not None:
            assert self.h is not None  # given with G
            parts.append((self.G, self.h))
        if not parts:
            return None, None
        return np.vstack([G for G, _ in parts]), np.concatenate([h for _, h in parts])

    def to_qpsolvers(self) -> qpsolvers.Problem:
        """The qpsolvers problem, dense, the rows as :meth:`one_sided`'s ``G' x <= h'``."""
        G, h = self.one_sided()
        return load("qpsolvers").Problem(self.P, self.q, G, h, self.A, self.b, self.lb, self.ub)

    def bound_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """The finite bounds as rows ``-x <= -lb``, ``x <= ub`` (``(rows, sides)``), which
        Clarabel takes after :meth:`one_sided`'s (backends/clarabel.py)."""
        eye = np.eye(len(self.q))
        low, up = np.isfinite(self.lb), np.isfinite(self.ub)
        return np.vstack([-eye[low], eye[up]]), np.concatenate([-self.lb[low], self.ub[up]])

    def bound_multipliers(self, z: np.ndarray | None) -> np.ndarray | None:
        """The multipliers of the bounds, from those of all rows ending with
        :meth:`bound_rows`' (after :meth:`one_sided`'s ``G'``)."""
        if z is None:
            return None
        low, up = np.isfinite(self.lb), np.isfinite(self.ub)
        at, n_low = 2 * self.rows + self.one_sided_rows, int(np.count_nonzero(low))
        z_box = np.zeros(len(self.q))
        z_box[low] -= z[at : at + n_low]
        z_box[up] += z[at + n_low :]
        return z_box

    def split_rows(self, z: np.ndarray | None) -> np.ndarray | None:
        """The multipliers of the two-sided rows, ``z_upper - z_lower``, from those of
        :meth:`one_sided`'s ``G`` (and whatever follows it)."""
        if z is None or self.C is None:
            return None
        m = self.rows
        return z[:m] - z[m : 2 * m]

    def one_sided_multipliers(self, z: np.ndarray | None) -> np.ndarray | None:
        """The multipliers of ``G x <= h``, from those of :meth:`one_sided`'s ``G'``."""
        if z is None or self.G is None:
            return None
        at = 2 * self.rows
        return np.array(z[at : at + len(self.G)])  # a copy: polish.py writes it


class Kept:
    """A backend's own solver object, kept from a level's solve to the same level's solve
    at the next sample (docs/qp.md, *Warm starts*). A backend that keeps one
    (``Backend.keeps``) and is handed a ``Kept`` updates ``solver`` when the new QP has the
    ``shape`` it was set up for (what the backend needs unchanged to update rather than
    build anew), else builds one and keeps it here. It pickles empty (the backends' objects
    do not pickle), its shape None."""

    def __init__(self, shape: tuple | None = None, solver: Any = None) -> None:
        self.shape = shape
        self.solver = solver

    def __reduce__(self):
        return Kept, ()


@dataclass
class BackendResult:
    """What one backend solve gave, whatever happened.

    ``x`` is None unless ``status == "optimal"``; ``y``, ``z``, ``z_g``, ``z_box`` are the
    multipliers of ``A x = b``, of the two-sided rows ``C x``, of the one-sided rows
    ``G x <= h`` and of the bounds (positive where the upper side holds, negative where the
    lower side does), stationarity ``P x + q + A^T y + C^T z + G^T z_g + z_box = 0``, and
    for an infeasible QP whatever the backend
    returned (a Farkas certificate for some). ``solve_time`` is the backend call itself,
    ``build_time`` the conversion to its format (and the polish); ``raw_status`` is the
    backend's own word; ``polished`` says whether ``x`` is the polished one (polish.py).
    """

    status: str
    x: np.ndarray | None = None
    y: np.ndarray | None = None
    z: np.ndarray | None = None
    z_g: np.ndarray | None = None
    z_box: np.ndarray | None = None
    solve_time: float = 0.0
    build_time: float = 0.0
    raw_status: str = ""
    polished: bool = False


@functools.cache
def load(module: str) -> types.ModuleType:
    """The module ``module`` (qpsolvers or a backend), imported at its first use, not with
    ``sns_vs_qp``, and kept: the calls of a solve look it up without an import statement."""
    return importlib.import_module(module)


def all_finite(x: np.ndarray) -> bool:
    """Whether every entry of ``x`` is finite (in Python floats: a backend's small vectors)."""
    return all(map(math.isfinite, x.ravel().tolist()))
