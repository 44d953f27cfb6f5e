"""DAQP (an exact active set) called through ``daqp.solve``.

Not through qpsolvers, which keeps none of DAQP's exit flag (an infeasible QP would read as
a failure) and ignores a warm start. ``daqp-hier`` calls it with break points
(:func:`daqp_call`).
"""

from __future__ import annotations

import time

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
        return BackendResult(status="failed", raw_status=f"{type(exc).__name__}: {exc}",
                             solve_time=time.perf_counter() - start)
    solve_time = time.perf_counter() - start
    solved = exitflag in DAQP_SOLVED and all_finite(x)
    status = "optimal" if solved else {DAQP_INFEASIBLE: "infeasible", DAQP_TIME_LIMIT: "timeout"}.get(
        exitflag, "failed")
    return BackendResult(status=status, x=np.asarray(x) if solved else None, y=info["lam"] if solved else None,
                         solve_time=solve_time, raw_status=f"exitflag {exitflag}, {info['iterations']} iterations")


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
