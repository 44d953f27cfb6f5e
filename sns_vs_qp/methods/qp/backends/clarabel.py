"""Clarabel called through its own ``DefaultSolver``.

Not through qpsolvers, whose conversion makes a CSC matrix of each block and stacks them:
here the rows are stacked densely and converted once, the same matrices qpsolvers builds.
"""

from __future__ import annotations

import time

import numpy as np

from .types import Backend, BackendResult, LevelQP, all_finite, load

#: Clarabel's status of a solve stopped by its ``time_limit``.
CLARABEL_TIME_LIMIT = "MaxTime"


def solve_clarabel(backend: Backend, qp: LevelQP, time_limit: float, initvals: np.ndarray | None) -> BackendResult:
    """Clarabel's ``DefaultSolver`` on ``qp``: the equalities ``A x = b`` in a zero cone, then
    :meth:`~sns_vs_qp.methods.qp.backends.types.LevelQP.one_sided`'s rows and the finite
    bounds as ``-x <= -lb``, ``x <= ub`` in a nonnegative cone (CSC, ``P`` whole); its
    settings from the table. Clarabel takes no warm start: ``initvals`` is not used."""
    clarabel, spa = load("clarabel"), load("scipy.sparse")
    start = time.perf_counter()
    meq = qp.equalities
    G, h = qp.one_sided()
    box, box_sides = qp.bound_rows()
    rows = np.vstack([M for M in (qp.A, G, box) if M is not None])
    sides = np.concatenate([v for v in (qp.b, h, box_sides) if v is not None])
    cones = [clarabel.NonnegativeConeT(len(sides) - meq)]
    if meq:
        cones.insert(0, clarabel.ZeroConeT(meq))
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    for option, value in backend.options(time_limit).items():
        setattr(settings, option, value)
    try:
        solver = clarabel.DefaultSolver(spa.csc_matrix(qp.P), qp.q, spa.csc_matrix(rows), sides, cones, settings)
        solve_start = time.perf_counter()
        result = solver.solve()
    except Exception as exc:  # a backend that raises is a failed level, with its message
        return BackendResult(status="failed", raw_status=f"{type(exc).__name__}: {exc}",
                             build_time=time.perf_counter() - start)
    end = time.perf_counter()
    raw = str(result.status)
    x = np.array(result.x)
    if raw == "Solved" and all_finite(x):
        status = "optimal"
    elif raw in backend.infeasible:
        status = "infeasible"
    else:
        status = "timeout" if raw == CLARABEL_TIME_LIMIT else "failed"
    z = np.array(result.z[meq:])
    return BackendResult(status=status, x=x if status == "optimal" else None, y=np.array(result.z[:meq]),
                         z=qp.split_rows(z), z_g=qp.one_sided_multipliers(z), z_box=qp.bound_multipliers(z),
                         solve_time=end - solve_start, build_time=solve_start - start, raw_status=raw)
