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
    n, m = len(qp.q), qp.rows
    C, lower, upper = np.eye(n), qp.lb, qp.ub
    if m:
        assert qp.C is not None and qp.c_lower is not None and qp.c_upper is not None  # m = len(C)
        C = np.vstack([qp.C, C])
        lower, upper = np.concatenate([qp.c_lower, qp.lb]), np.concatenate([qp.c_upper, qp.ub])
    mg = qp.one_sided_rows
    if mg:
        assert qp.G is not None and qp.h is not None  # mg = len(G)
        C = np.vstack([C[:m], qp.G, C[m:]])
        lower = np.concatenate([lower[:m], np.full(mg, -np.inf), lower[m:]])
        upper = np.concatenate([upper[:m], qp.h, upper[m:]])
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
