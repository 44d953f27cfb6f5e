"""proxqp called through its dense ``QP`` object.

Not through qpsolvers: its one-call ``dense.solve`` cannot cap proxqp's inner iterations
(PROXQP_MAX_ITER_IN), which, with PROXQP_MAX_ITER, bound a backend with no time limit.
"""

from __future__ import annotations

import time

import numpy as np

from .types import Backend, BackendResult, LevelQP, all_finite


def solve_proxqp(backend: Backend, qp: LevelQP, time_limit: float, initvals: np.ndarray | None) -> BackendResult:
    """proxqp's dense ``QP`` object on ``qp``, ``l <= C' x <= u`` with ``C' = [C; G; I]``,
    ``l = [c_lower; -inf; lb]``, ``u = [c_upper; h; ub]``, its settings from the table (accuracy, and
    both iteration caps: qpsolvers' one-call ``dense.solve`` takes no inner cap,
    PROXQP_MAX_ITER_IN), warm-started at ``initvals``."""
    from proxsuite import proxqp

    start = time.perf_counter()
    n, m, mg = len(qp.q), qp.rows, qp.one_sided_rows
    one_sided = None if qp.G is None else np.full(mg, -np.inf)
    C = np.vstack([M for M in (qp.C, qp.G, np.eye(n)) if M is not None])
    lower = np.concatenate([v for v in (qp.c_lower, one_sided, qp.lb) if v is not None])
    upper = np.concatenate([v for v in (qp.c_upper, qp.h, qp.ub) if v is not None])
    solve_start = time.perf_counter()
    solver = proxqp.dense.QP(n, qp.equalities, len(C))
    for option, value in {**backend.accuracy, **backend.fixed}.items():
        setattr(solver.settings, option, value)
    solver.init(qp.P, qp.q, qp.A, qp.b, C, lower, upper)
    if initvals is None:
        solver.solve()
    else:
        solver.solve(initvals, None, None)
    end = time.perf_counter()
    results = solver.results
    raw = results.info.status.name
    found = raw == "PROXQP_SOLVED" and all_finite(results.x)
    status = "optimal" if found else "infeasible" if raw in backend.infeasible else "failed"
    return BackendResult(status=status, x=results.x if found else None, y=results.y, z=results.z[:m],
                         z_g=results.z[m : m + mg] if mg else None, z_box=results.z[m + mg :],
                         solve_time=end - solve_start, build_time=solve_start - start,
                         raw_status=raw)
