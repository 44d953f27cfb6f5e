"""The backends called through ``qpsolvers.solve_problem`` (piqp).

The rows go as ``G' = [C; -C; G]``, dense, the format the backend takes
(:meth:`~sns_vs_qp.methods.qp.backends.types.LevelQP.to_qpsolvers`), so that qpsolvers
never converts and never warns.
"""

from __future__ import annotations

import time
import warnings
from typing import TYPE_CHECKING

import numpy as np

from .types import Backend, BackendResult, LevelQP, all_finite

if TYPE_CHECKING:
    import qpsolvers


def info_status(solution: qpsolvers.Solution) -> str:
    """The status of piqp: ``extras["info"].status`` (an enum or a string)."""
    status = solution.extras["info"].status
    return getattr(status, "name", str(status))


def solve_through_qpsolvers(backend: Backend, qp: LevelQP, time_limit: float,
                             initvals: np.ndarray | None) -> BackendResult:
    """``qpsolvers.solve_problem`` of ``qp`` on ``backend``; never raises for a backend's failure.

    The warnings of the call are caught: a plain ``UserWarning`` is qpsolvers reporting the
    backend's status (kept in ``raw_status``), anything else (a format conversion, a
    deprecated option) is issued again to the caller.
    """
    import qpsolvers

    start = time.perf_counter()
    problem = qp.to_qpsolvers()
    options = backend.options(time_limit)
    build_time = time.perf_counter() - start
    error: Exception | None = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            solution = qpsolvers.solve_problem(
                problem, solver=backend.name, initvals=initvals if backend.warm_start else None, **options
            )
        except Exception as exc:  # a backend that raises is a failed level, with its message
            error = exc
    for warning in caught:
        if warning.category is not UserWarning:
            warnings.warn(warning.message, warning.category, stacklevel=4)
    if error is not None:
        return BackendResult(status="failed", build_time=build_time,
                             raw_status=f"{type(error).__name__}: {error}",
                             solve_time=time.perf_counter() - start - build_time)
    assert backend.raw_status is not None  # a backend called through qpsolvers reads its status (Backend)
    raw = backend.raw_status(solution)
    solve_time = solution.solve_time or 0.0
    build_time += solution.build_time or 0.0
    if solution.found and solution.x is not None and all_finite(solution.x):
        status = "optimal"
    elif raw in backend.infeasible:
        status = "infeasible"
    elif backend.time_limit_option is not None and solve_time >= time_limit:
        status = "timeout"
    else:
        status = "failed"
    return BackendResult(
        status=status,
        x=solution.x if status == "optimal" else None,
        y=solution.y,
        z=qp.split_rows(solution.z),
        z_g=qp.one_sided_multipliers(solution.z),
        z_box=solution.z_box,
        solve_time=solve_time,
        build_time=build_time,
        raw_status=raw,
    )
