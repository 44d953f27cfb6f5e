"""The table of the backends (:data:`BACKENDS`) and the one call over it (:func:`solve_level_qp`).

A row per backend: its accuracy options in its own names (all set to
:data:`~sns_vs_qp.tolerances.QP_EPS_ABS`, qpbenchmark's mapping), the matrix format it takes,
its time-limit option if it has one, its iteration caps, whether it takes a warm start, and
how it reports an infeasible QP.
"""

from __future__ import annotations

import time

import numpy as np

from ....errors import MethodError
from ....tolerances import PROXQP_MAX_ITER, PROXQP_MAX_ITER_IN, QP_EPS_ABS
from .clarabel import solve_clarabel
from .daqp import solve_daqp
from .osqp import solve_osqp
from .proxqp import solve_proxqp
from .qpsolvers import info_status, solve_through_qpsolvers
from .quadprog import QUADPROG_INFEASIBLE, solve_quadprog
from .types import Backend, BackendResult, Kept, LevelQP, load

#: proxqp and piqp name their residual, duality-gap and infeasibility tolerances alike.
_RESIDUALS_AND_GAP = {"eps_abs": QP_EPS_ABS, "eps_rel": 0.0, "check_duality_gap": True,
                      "eps_duality_gap_abs": QP_EPS_ABS, "eps_duality_gap_rel": 0.0,
                      "eps_primal_inf": QP_EPS_ABS, "eps_dual_inf": QP_EPS_ABS}

#: One row per backend; the docs' accuracy table is this table
#: (scripts/agreement_table.py prints it). quadprog (Goldfarb-Idnani, exact active set) has
#: no tolerance to set; OSQP's iteration cap is raised from its default 4000, too few for
#: 1e-9 with first-order steps, so that its time limit stops it instead; proxqp's caps
#: (tolerances.PROXQP_MAX_ITER) stand in for the time limit it does not have.
BACKENDS: dict[str, Backend] = {
    b.name: b
    for b in (
        Backend(
            "proxqp",
            accuracy=_RESIDUALS_AND_GAP,
            sparse=False, time_limit_option=None, warm_start=True, raw_status=None,
            infeasible=frozenset({"PROXQP_PRIMAL_INFEASIBLE"}),
            fixed={"max_iter": PROXQP_MAX_ITER, "max_iter_in": PROXQP_MAX_ITER_IN}, direct=solve_proxqp,
        ),
        Backend(
            "osqp",
            accuracy={"eps_abs": QP_EPS_ABS, "eps_rel": 0.0, "eps_prim_inf": QP_EPS_ABS, "eps_dual_inf": QP_EPS_ABS,
                      "polishing": True},
            sparse=True, time_limit_option="time_limit", warm_start=True, raw_status=None,
            infeasible=frozenset({"primal infeasible", "primal infeasible inaccurate"}),
            fixed={"max_iter": 100_000}, direct=solve_osqp, keeps=True,
        ),
        Backend(
            "clarabel",
            accuracy={"tol_feas": QP_EPS_ABS, "tol_gap_abs": QP_EPS_ABS, "tol_gap_rel": 0.0,
                      "tol_infeas_abs": QP_EPS_ABS, "tol_infeas_rel": QP_EPS_ABS},
            sparse=True, time_limit_option="time_limit", warm_start=False, raw_status=None,
            infeasible=frozenset({"PrimalInfeasible", "AlmostPrimalInfeasible"}), direct=solve_clarabel,
        ),
        Backend(
            "daqp",
            accuracy={"primal_tol": QP_EPS_ABS, "dual_tol": QP_EPS_ABS},
            sparse=False, time_limit_option="time_limit", warm_start=True, raw_status=None,
            infeasible=frozenset(), direct=solve_daqp, active_set=True,  # its exit flag says it (daqp_call)
        ),
        Backend(
            "quadprog",
            accuracy={},
            sparse=False, time_limit_option=None, warm_start=False, raw_status=None,
            infeasible=frozenset({QUADPROG_INFEASIBLE}), direct=solve_quadprog, active_set=True,
        ),
        Backend(
            "piqp",
            accuracy=_RESIDUALS_AND_GAP,
            sparse=False, time_limit_option=None, warm_start=False, raw_status=info_status,
            infeasible=frozenset({"PIQP_PRIMAL_INFEASIBLE"}),
        ),
    )
}


def installed_backends() -> list[str]:
    """The backends of :data:`BACKENDS` that qpsolvers finds installed, in table order."""
    import qpsolvers

    return [name for name in BACKENDS if name in qpsolvers.available_solvers]


def check_backend(name: str) -> Backend:
    """The table row of backend ``name``; MethodError if it is unknown or not installed."""
    backend = BACKENDS.get(name) if isinstance(name, str) else None
    if backend is not None and name in load("qpsolvers").available_solvers:
        return backend
    installed = ", ".join(installed_backends()) or "none"
    if backend is None:
        raise MethodError(f"unknown QP backend {name!r}; installed backends: {installed}")
    raise MethodError(f"QP backend {name!r} is not installed; installed backends: {installed}")


def check_time_limit(time_limit: float) -> None:
    """MethodError unless the per-solve time limit is a positive number of seconds."""
    if not time_limit > 0.0:
        raise MethodError(f"time_limit: must be > 0 seconds, got {time_limit}")


def solve_level_qp(qp: LevelQP, backend: str, time_limit: float, initvals: np.ndarray | None = None,
                   kept: Kept | None = None) -> BackendResult:
    """Solve one level QP with ``backend`` (checked with :func:`check_backend` by the
    caller) within its own ``time_limit`` [s] where it has one; a warm start ``initvals``
    goes to the backends that take one, ``kept`` (the object kept from the last sample) to
    those that keep theirs (``Backend.keeps``), the others build theirs anew."""
    if qp.infeasible:
        return BackendResult(status="infeasible", raw_status="presolve: inconsistent equality rows")
    spec = BACKENDS[backend]
    keep = (kept,) if spec.keeps and kept is not None else ()
    result = (spec.direct or solve_through_qpsolvers)(spec, qp, time_limit, initvals, *keep)
    if result.status == "optimal" and not spec.active_set:
        from ..polish import polish  # polish.py builds on the backends' types

        start = time.perf_counter()
        result.polished = polish(qp, result)
        result.build_time += time.perf_counter() - start
    return result
