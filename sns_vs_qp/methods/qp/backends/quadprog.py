"""quadprog (Goldfarb-Idnani, an exact active set) called through ``quadprog.solve_qp``.

Not through qpsolvers: on the small level QPs of a hierarchy qpsolvers' checks and
conversions cost more than quadprog's solve (docs/speed.md).
"""

from __future__ import annotations

import functools
import math
import time

import numpy as np

from .types import Backend, BackendResult, LevelQP, all_finite

#: The message with which quadprog refuses a QP whose constraints it finds inconsistent.
QUADPROG_INFEASIBLE = "constraints are inconsistent, no solution"


@functools.lru_cache(maxsize=32)
def _box_rows(n: int) -> np.ndarray:
    """``[I; -I]``, quadprog's rows of a box of n variables (read only, copied into R)."""
    rows = np.vstack([np.eye(n), -np.eye(n)])
    rows.flags.writeable = False
    return rows


def solve_quadprog(backend: Backend, qp: LevelQP, time_limit: float, initvals: np.ndarray | None) -> BackendResult:
    """``quadprog.solve_qp`` of ``qp``: ``min 1/2 x^T P x - a^T x`` s.t. ``R x >= r``, the
    first ``meq`` rows equalities, with ``R = [-A; -G'; I; -I]``, ``r = -[b; h'; -lb; ub]``
    (``G``, ``h`` of :meth:`~.types.LevelQP.one_sided`) as qpsolvers builds them, the infinite
    bounds left out, and its multipliers split back into ``y`` and ``z``. quadprog says
    "infeasible" (and "not positive definite") only by raising a ValueError."""
    import quadprog

    start = time.perf_counter()
    n, meq, m, mg = len(qp.q), qp.equalities, qp.rows, qp.one_sided_rows
    # Python sums, cached [I; -I]: qp-cascade[quadprog]'s whole call 5.05 vs 5.57 pinv with numpy's masks (bench)
    bounded = math.isfinite(sum(qp.ub.tolist()) - sum(qp.lb.tolist()))
    if bounded:
        n_low = n_up = n
    else:
        low, up = np.isfinite(qp.lb), np.isfinite(qp.ub)
        n_low, n_up = int(np.count_nonzero(low)), int(np.count_nonzero(up))
    at = meq + 2 * m + mg
    rows = np.empty((at + n_low + n_up, n))  # R, row by row
    c = np.empty(len(rows))
    if meq:
        assert qp.A is not None and qp.b is not None  # meq = len(A)
        np.negative(qp.A, out=rows[:meq])
        np.negative(qp.b, out=c[:meq])
    if m:  # -G x >= -h with G = [C; -C], h = [c_upper; -c_lower] (LevelQP.one_sided)
        assert qp.C is not None and qp.c_lower is not None and qp.c_upper is not None  # m = len(C)
        np.negative(qp.C, out=rows[meq : meq + m])
        rows[meq + m : meq + 2 * m] = qp.C
        np.negative(qp.c_upper, out=c[meq : meq + m])
        c[meq + m : meq + 2 * m] = qp.c_lower
    if mg:  # -G x >= -h
        assert qp.G is not None and qp.h is not None  # mg = len(G)
        np.negative(qp.G, out=rows[meq + 2 * m : at])
        np.negative(qp.h, out=c[meq + 2 * m : at])
    if bounded:
        rows[at:] = _box_rows(n)
        c[at : at + n] = qp.lb
        np.negative(qp.ub, out=c[at + n :])
    else:
        rows[at : at + n_low] = np.eye(n)[low]
        c[at : at + n_low] = qp.lb[low]
        rows[at + n_low :] = -np.eye(n)[up]
        c[at + n_low :] = -qp.ub[up]
    solve_start = time.perf_counter()
    try:
        x, _, _, _, multipliers, _ = quadprog.solve_qp(qp.P, -qp.q, rows.T, c, meq)
    except ValueError as exc:
        end, raw = time.perf_counter(), str(exc)
        status = "infeasible" if raw in backend.infeasible else "failed"
        return BackendResult(status=status, solve_time=end - solve_start, build_time=solve_start - start,
                             raw_status=raw)
    end = time.perf_counter()
    found = all_finite(x)
    if bounded:
        z_box = multipliers[at + n :] - multipliers[at : at + n]
    else:
        z_box = np.zeros(n)
        z_box[low] -= multipliers[at : at + n_low]
        z_box[up] += multipliers[at + n_low :]
    return BackendResult(status="optimal" if found else "failed", x=x if found else None, y=multipliers[:meq],
                         z=qp.split_rows(multipliers[meq:]), z_g=qp.one_sided_multipliers(multipliers[meq:]),
                         z_box=z_box, solve_time=end - solve_start,
                         build_time=solve_start - start, raw_status="found" if found else "found, not finite")
