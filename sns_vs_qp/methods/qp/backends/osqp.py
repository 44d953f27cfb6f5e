"""OSQP called through its own ``OSQP`` object.

Not through qpsolvers: the certificate of an infeasible QP (``prim_inf_cert``) is kept as
the multipliers, for the Farkas proof (qp/certificates.py).
"""

from __future__ import annotations

import time

import numpy as np

from .types import Backend, BackendResult, Kept, LevelQP, all_finite


def solve_osqp(backend: Backend, qp: LevelQP, time_limit: float, initvals: np.ndarray | None,
               kept: Kept | None = None) -> BackendResult:
    """OSQP's own ``OSQP`` object on ``qp``, ``l <= A' x <= u`` with ``A' = [A; C; G; I]``,
    ``l = [b; c_lower; -inf; lb]``, ``u = [b; c_upper; h; ub]`` (CSC, the upper triangle of ``P``),
    its settings from the table, warm-started at ``initvals``; for an infeasible QP its
    certificate is returned as the multipliers. With ``kept``, the ``OSQP`` object of the
    last sample is updated (``update``: new values in the same sparsity, its factorisation
    redone on them) when the sizes, the sparsity of ``P`` and ``A'`` and the time limit are
    this QP's, and starts from its last duals and step size with ``initvals``; the object
    solved is kept there."""
    import osqp
    import scipy.sparse as spa

    start = time.perf_counter()
    n, m, meq, mg = len(qp.q), qp.rows, qp.equalities, qp.one_sided_rows
    no_lower = None if qp.G is None else np.full(mg, -np.inf)
    rows = np.vstack([M for M in (qp.A, qp.C, qp.G, np.eye(n)) if M is not None])
    lower = np.concatenate([v for v in (qp.b, qp.c_lower, no_lower, qp.lb) if v is not None])
    upper = np.concatenate([v for v in (qp.b, qp.c_upper, qp.h, qp.ub) if v is not None])
    P, A = spa.triu(qp.P, format="csc"), spa.csc_matrix(rows)
    shape = None if kept is None else (n, len(rows), time_limit, *(v.tobytes() for M in (P, A)
                                                                     for v in (M.indptr, M.indices)))
    if kept is not None and kept.shape == shape:
        solver = kept.solver
        solver.update(q=qp.q, l=lower, u=upper, Px=P.data, Ax=A.data)
    else:
        solver = osqp.OSQP()
        solver.setup(P=P, q=qp.q, A=A, l=lower, u=upper, verbose=False, time_limit=time_limit, **backend.accuracy,
                     **backend.fixed)
        if kept is not None:
            kept.shape, kept.solver = shape, solver
    if initvals is not None:
        solver.warm_start(x=initvals)
    solve_start = time.perf_counter()
    results = solver.solve(raise_error=False)
    end = time.perf_counter()
    raw = results.info.status
    found = raw == "solved" and all_finite(results.x)
    status = ("optimal" if found else "infeasible" if raw in backend.infeasible
              else "timeout" if raw == "run time limit reached" else "failed")
    y = results.prim_inf_cert if status == "infeasible" else results.y
    return BackendResult(status=status, x=results.x if found else None, y=y[:meq], z=y[meq : meq + m] if m else None,
                         z_g=y[meq + m : meq + m + mg] if mg else None, z_box=y[meq + m + mg :],
                         solve_time=end - solve_start, build_time=solve_start - start,
                         raw_status=raw)
