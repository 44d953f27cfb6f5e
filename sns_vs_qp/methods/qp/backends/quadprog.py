"""quadprog (Goldfarb-Idnani, an exact active set) called through ``quadprog.solve_qp``.

Not through qpsolvers: on the small level QPs of a hierarchy qpsolvers' checks and
conversions cost more than quadprog's solve (docs/speed.md).
"""

from __future__ import annotations

import functools
import math
import time

import numpy as np

from .types import Backend, BackendResult, LevelQP, all_finite, load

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
    quadprog = load("quadprog")
    start = time.perf_counter()
    A, C, G = qp.A, qp.C, qp.G
    n, meq, m, mg = len(qp.q), qp.equalities, qp.rows, qp.one_sided_rows
    # Python sums and a cached [I; -I] rather than numpy's masks (docs/speed.md, *The QP methods' whole call*)
    bounded = math.isfinite(sum(qp.ub.tolist()) - sum(qp.lb.tolist()))
    at = meq + 2 * m + mg
    rows, sides = [], []  # R and r, block by block, joined once
    if A is not None:
        assert qp.b is not None  # given with A
        rows.append(-A)
        sides.append(-qp.b)
    if C is not None:  # -G x >= -h with G = [C; -C], h = [c_upper; -c_lower] (LevelQP.one_sided)
        assert qp.c_lower is not None and qp.c_upper is not None  # given with C
        rows += (-C, C)
        sides += (-qp.c_upper, qp.c_lower)
    if G is not None:  # -G x >= -h
        assert qp.h is not None  # given with G
        rows.append(-G)
        sides.append(-qp.h)
    if bounded:
        rows.append(_box_rows(n))
        sides += (qp.lb, -qp.ub)
    else:
        low, up = np.isfinite(qp.lb), np.isfinite(qp.ub)
        rows += (np.eye(n)[low], -np.eye(n)[up])
        sides += (qp.lb[low], -qp.ub[up])
    R, c = np.concatenate(rows), np.concatenate(sides)
    solve_start = time.perf_counter()
    try:
        x, _, _, _, multipliers, _ = quadprog.solve_qp(qp.P, -qp.q, R.T, c, meq)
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
        n_low = int(np.count_nonzero(low))
        z_box = np.zeros(n)
        z_box[low] -= multipliers[at : at + n_low]
        z_box[up] += multipliers[at + n_low :]
    rest = multipliers[meq:at]  # those of G' (LevelQP.one_sided)
    return BackendResult(status="optimal" if found else "failed", x=x if found else None, y=multipliers[:meq],
                         z=qp.split_rows(rest), z_g=qp.one_sided_multipliers(rest),
                         z_box=z_box, solve_time=end - solve_start,
                         build_time=solve_start - start, raw_status="found" if found else "found, not finite")
