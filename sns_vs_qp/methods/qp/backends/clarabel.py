"""Clarabel called through its own ``DefaultSolver``.

Not through qpsolvers: its conversion (a CSC matrix per block, stacked in CSC) costs
several times Clarabel's own solve of a level QP; here the rows are stacked densely and
converted once, the same matrices qpsolvers would build.
"""

from __future__ import annotations

import time

import numpy as np

from .types import Backend, BackendResult, LevelQP, all_finite, load


def solve_clarabel(backend: Backend, qp: LevelQP, time_limit: float, initvals: np.ndarray | None) -> BackendResult:
    """Clarabel's ``DefaultSolver`` on ``qp``: the equalities ``A x = b`` in a zero cone, then
    :meth:`~sns_vs_qp.methods.qp.backends.types.LevelQP.one_sided`'s rows and the finite
    bounds as ``-x <= -lb``, ``x <= ub`` in a nonnegative cone (CSC, ``P`` whole); its
    settings from the table. Clarabel takes no warm start: ``initvals`` is not used."""
    clarabel, spa = load("clarabel"), load("scipy.sparse")
    start = time.perf_counter()
    n, meq = len(qp.q), qp.equalities
    G, h = qp.one_sided()
    eye = np.eye(n)
    low, up = np.isfinite(qp.lb), np.isfinite(qp.ub)
    rows = np.vstack([M for M in (qp.A, G, -eye[low], eye[up]) if M is not None])
    sides = np.concatenate([v for v in (qp.b, h, -qp.lb[low], qp.ub[up]) if v is not None])
    cones = [clarabel.NonnegativeConeT(len(sides) - meq)]
    if meq:
        cones.insert(0, clarabel.ZeroConeT(meq))
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    for option, value in backend.options(time_limit).items():
        setattr(settings, option, value)
    solver = clarabel.DefaultSolver(spa.csc_matrix(qp.P), qp.q, spa.csc_matrix(rows), sides, cones, settings)
    solve_start = time.perf_counter()
    result = solver.solve()
    end = time.perf_counter()
    raw = str(result.status)
    x = np.array(result.x)
    if raw == "Solved" and all_finite(x):
        status = "optimal"
    elif raw in backend.infeasible:
        status = "infeasible"
    elif end - solve_start >= time_limit:
        status = "timeout"
    else:
        status = "failed"
    z = np.array(result.z[meq:])
    return BackendResult(status=status, x=x if status == "optimal" else None, y=np.array(result.z[:meq]),
                         z=qp.split_rows(z), z_g=qp.one_sided_multipliers(z), z_box=qp.bound_multipliers(z),
                         solve_time=end - solve_start, build_time=solve_start - start, raw_status=raw)
