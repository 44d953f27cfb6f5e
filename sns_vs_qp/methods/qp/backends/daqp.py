"""DAQP (an exact active set) called through ``daqp.solve``, or its kept ``daqp.Model``.

Not through qpsolvers, which keeps none of DAQP's exit flag (an infeasible QP would read as
a failure) and ignores a warm start. ``daqp-hier`` calls it with break points
(:func:`daqp_call`), and from a warm start through a :class:`DaqpWorkspace`.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from .types import Backend, BackendResult, LevelQP, all_finite, load

#: DAQP's exit flags (https://darnstrom.github.io/daqp/parameters, ``DAQP_EXIT_*``): 1
#: optimal, 2 soft optimal (a hierarchy's usual answer), -1 infeasible, -7 time limit;
#: the other negatives (cycling, unbounded, iteration limit, non-convex, overdetermined
#: initial set, unsupported) are failures. These: the solved ones.
DAQP_SOLVED = (1, 2)
#: DAQP's exit flag of an infeasible QP.
DAQP_INFEASIBLE = -1
#: DAQP's exit flag of a QP stopped by its time limit.
DAQP_TIME_LIMIT = -7

#: DAQP's infinity: a bound beyond it is no bound.
DAQP_INF = 1e30


def daqp_call(backend: Backend, H, f, A, bupper, blower, sense, time_limit: float, primal_start,
              **options) -> BackendResult:
    """One ``daqp.solve`` with the accuracy and options of ``backend`` (DAQP's row of the
    table) and ``time_limit``, its exit flag mapped
    to a status (:data:`DAQP_SOLVED`, :data:`DAQP_INFEASIBLE`, :data:`DAQP_TIME_LIMIT`, else
    failed); never raises. ``y`` holds all of DAQP's multipliers (simple bounds first) when
    solved: on other exits DAQP leaves them unset."""
    daqp = load("daqp")
    start = time.perf_counter()
    try:
        x, _, exitflag, info = daqp.solve(H, f, A, bupper, blower, sense, primal_start=primal_start,
                                          time_limit=time_limit, **backend.accuracy, **backend.fixed,
                                          **options)
    except Exception as exc:  # a backend that raises is a failed solve, with its message
        return _raised(exc, start)
    return _daqp_result(x, exitflag, info, time.perf_counter() - start)


def _daqp_result(x: np.ndarray, exitflag: int, info: dict, solve_time: float) -> BackendResult:
    """The result of one DAQP solve: its exit flag mapped to a status (:func:`daqp_call`)."""
    solved = exitflag in DAQP_SOLVED and all_finite(x)
    status = "optimal" if solved else {DAQP_INFEASIBLE: "infeasible", DAQP_TIME_LIMIT: "timeout"}.get(
        exitflag, "failed")
    return BackendResult(status=status, x=np.asarray(x) if solved else None, y=info["lam"] if solved else None,
                         solve_time=solve_time, raw_status=f"exitflag {exitflag}, {info['iterations']} iterations")


def _raised(exc: Exception, start: float) -> BackendResult:
    """A DAQP call that raised: a failed solve, with its message."""
    return BackendResult(status="failed", raw_status=f"{type(exc).__name__}: {exc}",
                         solve_time=time.perf_counter() - start)


class DaqpWorkspace:
    """A ``daqp.Model`` kept from one solve to the next of the same ``layout``: DAQP's
    workspace for a loop (its docs, *Using a Workspace*), which keeps its memory, its
    factorisation of ``H``, its settings and the working set its last solve ended with.

    :meth:`setup` makes one on a first problem; :meth:`solve` hands a new problem's ``A``,
    ``bupper`` and ``blower`` to ``Model.update`` and solves it from that working set:
    ``update`` forms DAQP's problem anew and starts from the constraints still marked active
    (the bounds active at the last solution; DAQP marks every row with ``blower = bupper``
    active itself). It pickles empty (a ``daqp.Model`` does not pickle), its layout None.

    Parameters
    ----------
    layout : what the problems it solves share: the shapes of ``A`` and the break points.
    model : the ``daqp.Model``, set up.
    time_limit : its ``time_limit`` setting [s].
    """

    def __init__(self, layout: tuple | None = None, model=None, time_limit: float = 0.0) -> None:
        self.layout = layout
        self.model = model
        self.time_limit = time_limit

    def __reduce__(self):
        return DaqpWorkspace, ()

    @staticmethod
    @functools.cache
    def available() -> bool:
        """Whether the installed DAQP has ``daqp.Model``."""
        return hasattr(load("daqp"), "Model")

    @classmethod
    def setup(cls, backend: Backend, layout: tuple, H, f, A, bupper, blower, sense, break_points, time_limit: float,
              primal_start, **options) -> tuple[DaqpWorkspace | None, BackendResult]:
        """A workspace set up on a problem, and the problem's result: the arguments and the
        result of :func:`daqp_call`; no workspace when the result is not optimal."""
        daqp = load("daqp")

        def set_up() -> tuple:
            model = daqp.Model()
            model.settings = {**backend.accuracy, **backend.fixed, **options, "time_limit": time_limit}
            return model, model.setup(H, f, A, bupper, blower, sense, break_points, primal_start=primal_start)[0]

        model, result = _model_solve(set_up, time.perf_counter())
        return (cls(layout, model, time_limit) if result.status == "optimal" else None), result

    def solve(self, A, bupper, blower, time_limit: float) -> BackendResult:
        """The result of a problem of the workspace's layout (its rows ``A`` and their sides
        ``bupper``, ``blower``; ``H``, ``f``, the break points those of the setup), solved
        from the working set of the last solve."""
        if time_limit != self.time_limit:
            self.model.settings = {"time_limit": time_limit}
            self.time_limit = time_limit
        model = self.model
        start = time.perf_counter()
        return _model_solve(lambda: (model, model.update(A=A, bupper=bupper, blower=blower)), start)[1]


def _model_solve(prepare: Callable[[], tuple[Any, int]], start: float) -> tuple[Any, BackendResult]:
    """``prepare()``, which sets up or updates a ``daqp.Model`` and returns it with that
    step's exit flag, then the model's solve when the step succeeded: the model (None when
    a call raised) and the result (:func:`daqp_call`), timed from ``start``."""
    try:
        model, exitflag = prepare()
        x, _, exitflag, info = model.solve() if exitflag >= 0 else _unsolved(exitflag)
    except Exception as exc:  # a backend that raises is a failed solve, with its message
        return None, _raised(exc, start)
    return model, _daqp_result(x, exitflag, info, time.perf_counter() - start)


def _unsolved(exitflag: int) -> tuple:
    """What ``Model.solve`` returns, for a setup or an update that failed with ``exitflag``."""
    return np.zeros(0), 0.0, exitflag, {"iterations": 0}


def solve_daqp(backend: Backend, qp: LevelQP, time_limit: float, initvals: np.ndarray | None) -> BackendResult:
    """``daqp.solve`` of ``qp``: the bounds as DAQP's simple bounds (infinite ones at
    :data:`DAQP_INF`), then the two-sided rows, then the one-sided ones (lower side
    ``-DAQP_INF``), then the equalities (sense 5, active and
    immutable), warm-started at ``initvals``."""
    start = time.perf_counter()
    n, m, meq = len(qp.q), qp.rows + qp.one_sided_rows, qp.equalities
    rows = [M for M in (qp.C, qp.G, qp.A) if M is not None]
    A = rows[0] if len(rows) == 1 else np.concatenate(rows) if rows else np.empty((0, n))
    one_sided = None if qp.G is None else np.full(len(qp.G), -DAQP_INF)
    upper = np.concatenate([v for v in (qp.ub, qp.c_upper, qp.h, qp.b) if v is not None])
    lower = np.concatenate([v for v in (qp.lb, qp.c_lower, one_sided, qp.b) if v is not None])
    np.clip(upper[:n], -DAQP_INF, DAQP_INF, out=upper[:n])  # an infinite bound at DAQP's infinity
    np.clip(lower[:n], -DAQP_INF, DAQP_INF, out=lower[:n])
    sense = np.zeros(n + m + meq, dtype=np.intc)
    sense[n + m :] = 5
    build_time = time.perf_counter() - start
    result = daqp_call(backend, qp.P, qp.q, A, upper, lower, sense, time_limit, initvals)
    result.build_time = build_time
    if result.y is not None:
        lam, mc = result.y, qp.rows
        result.y, result.z, result.z_box = lam[n + m :], lam[n : n + mc] if mc else None, lam[:n]
        if qp.G is not None:
            result.z_g = lam[n + mc : n + m]
    return result
