"""The QP backends behind ``qp-cascade``, ``qp-lexls`` and ``daqp-hier``: one table, one call.

Every level of a QP hierarchy is one QP in the form of qpsolvers,

    minimize    1/2 x^T P x + q^T x
    subject to  A x = b,   G x <= h,   lb <= x <= ub,

solved by one backend in the caller's process. This module is the only place that knows
the backends:

- :data:`BACKENDS`, one row per backend: its accuracy options in its own names (all set
  to :data:`~sns_vs_qp.tolerances.QP_EPS_ABS`, qpbenchmark's mapping), the matrix format
  it takes (dense numpy or CSC, so that qpsolvers never converts and never warns), its
  time-limit option if it has one, its iteration caps, whether it takes a warm start, and
  how it reports an infeasible QP.
- :func:`solve_level_qp` turns any outcome into a :class:`BackendResult` with a status,
  ``optimal``, ``infeasible``, ``failed`` or ``timeout``: a backend that raises, returns
  NaN or stops early never raises here.

A backend goes through ``qpsolvers.solve_problem``, except two called through their own
API with the matrices stacked as qpsolvers stacks them (the same QP, the same answer):
quadprog's ``solve_qp``, because on the small level QPs of a hierarchy qpsolvers' checks
and conversions cost more than quadprog's solve (docs/speed.md), and proxqp's dense
``QP``, because qpsolvers' call of it cannot cap its inner iterations.

Time limits are the backends' own: a backend with a time-limit option gets the method's
``time_limit`` through it, and a solve that stops there is a ``timeout`` level. The
library sets no hard limit of its own (a C loop that never returns cannot be stopped
from inside the process); a caller who needs one runs the call in
:func:`sns_vs_qp.benchmark.isolation.isolated_call`. proxqp, which has no time-limit
option, is bounded by its iteration caps.

qpsolvers and the backends are imported at the first solve, not with ``sns_vs_qp``.
"""

from __future__ import annotations

import functools
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ...errors import MethodError
from ...tolerances import PROXQP_MAX_ITER, PROXQP_MAX_ITER_IN, QP_EPS_ABS

if TYPE_CHECKING:
    import qpsolvers

#: The message with which quadprog refuses a QP whose constraints it finds inconsistent.
QUADPROG_INFEASIBLE = "constraints are inconsistent, no solution"


@dataclass(frozen=True)
class Backend:
    """How one backend is called.

    Attributes
    ----------
    name : the qpsolvers name.
    accuracy : the options that set its accuracy, in its own names.
    sparse : True when it takes ``scipy.sparse`` CSC matrices, False for dense numpy.
    time_limit_option : the name of its wall-clock limit [s], or None when it has none.
    warm_start : True when it is passed a primal initial guess.
    raw_status : reads the backend's own status from a ``qpsolvers.Solution``; None for a
        backend called directly.
    infeasible : the raw statuses that mean "primal infeasible".
    fixed : other options passed on every call (not accuracy): iteration caps, errors.
    direct : ``direct(backend, qp, time_limit, initvals) -> BackendResult``, the backend's
        own API called instead of qpsolvers (quadprog, proxqp: module docstring), or None.
    """

    name: str
    accuracy: dict
    sparse: bool
    time_limit_option: str | None
    warm_start: bool
    raw_status: Callable[[qpsolvers.Solution], str] | None
    infeasible: frozenset
    fixed: dict = field(default_factory=dict)
    direct: Callable[..., BackendResult] | None = None


def _info_status(solution: qpsolvers.Solution) -> str:
    """The status of osqp and piqp: ``extras["info"].status`` (an enum or a string)."""
    status = solution.extras["info"].status
    return getattr(status, "name", str(status))


def _found(solution: qpsolvers.Solution) -> str:
    """DAQP keeps no status in the qpsolvers solution: found or not."""
    return "found" if solution.found else "not found"


@functools.cache
def _box_rows(n: int) -> np.ndarray:
    """The rows of quadprog's ``C^T`` for the box of ``n`` variables, ``-[-I; I]``, with the
    very entries (signed zeros included) of qpsolvers' conversion."""
    rows = -np.vstack([-1.0 * np.eye(n), 1.0 * np.eye(n)])
    rows.setflags(write=False)
    return rows


def _quadprog(backend: Backend, qp: LevelQP, time_limit: float, initvals: np.ndarray | None) -> BackendResult:
    """``quadprog.solve_qp`` of ``qp``: ``min 1/2 x^T P x - a^T x`` s.t. ``C^T x >= c``, the
    first ``meq`` rows equalities, with ``C = -[A; G; -I; I]^T``, ``c = -[b; h; -lb; ub]``
    as qpsolvers builds them, and its multipliers split back into ``y`` and ``z``. quadprog
    says "infeasible" (and "not positive definite") only by raising a ValueError."""
    from quadprog import solve_qp

    start = time.perf_counter()
    n, meq, m_in = len(qp.q), 0 if qp.A is None else len(qp.A), qp.inequalities
    rows = np.empty((meq + m_in + 2 * n, n))  # C^T
    if meq:
        np.negative(qp.A, out=rows[:meq])
    if m_in:
        np.negative(qp.G, out=rows[meq : meq + m_in])
    rows[meq + m_in :] = _box_rows(n)
    c = -np.concatenate([v for v in (qp.b, qp.h) if v is not None] + [-qp.lb, qp.ub])
    solve_start = time.perf_counter()
    try:
        x, _, _, _, multipliers, _ = solve_qp(qp.P, -qp.q, rows.T, c, meq)
    except ValueError as exc:
        end, raw = time.perf_counter(), str(exc)
        status = "infeasible" if raw in backend.infeasible else "failed"
        return BackendResult(status=status, solve_time=end - solve_start, build_time=solve_start - start,
                             raw_status=raw)
    end = time.perf_counter()
    found = bool(np.isfinite(x).all())
    return BackendResult(status="optimal" if found else "failed", x=x if found else None, y=multipliers[:meq],
                         z=multipliers[meq : meq + m_in], solve_time=end - solve_start,
                         build_time=solve_start - start, raw_status="found" if found else "found, not finite")


def _proxqp(backend: Backend, qp: LevelQP, time_limit: float, initvals: np.ndarray | None) -> BackendResult:
    """proxqp's dense ``QP`` object on ``qp``, ``l <= C x <= u`` with ``C = [G; I]``,
    ``l = [-inf; lb]``, ``u = [h; ub]`` as qpsolvers builds them, its settings from the
    table (accuracy, and both iteration caps: qpsolvers' one-call ``dense.solve`` takes
    no inner cap, PROXQP_MAX_ITER_IN), warm-started at ``initvals``."""
    from proxsuite import proxqp

    start = time.perf_counter()
    n, m_in = len(qp.q), qp.inequalities
    C, lower, upper = np.eye(n), qp.lb, qp.ub
    if m_in:
        C = np.vstack([qp.G, C])
        lower, upper = np.concatenate([np.full(m_in, -np.inf), qp.lb]), np.concatenate([qp.h, qp.ub])
    solve_start = time.perf_counter()
    solver = proxqp.dense.QP(n, 0 if qp.A is None else len(qp.A), len(C))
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
    found = raw == "PROXQP_SOLVED" and bool(np.isfinite(results.x).all())
    status = "optimal" if found else "infeasible" if raw in backend.infeasible else "failed"
    return BackendResult(status=status, x=results.x if found else None, y=results.y, z=results.z[:m_in],
                         solve_time=end - solve_start, build_time=solve_start - start, raw_status=raw)


#: proxqp and piqp name their residual and duality-gap tolerances alike.
_RESIDUALS_AND_GAP = {"eps_abs": QP_EPS_ABS, "eps_rel": 0.0, "check_duality_gap": True,
                      "eps_duality_gap_abs": QP_EPS_ABS, "eps_duality_gap_rel": 0.0}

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
            fixed={"max_iter": PROXQP_MAX_ITER, "max_iter_in": PROXQP_MAX_ITER_IN}, direct=_proxqp,
        ),
        Backend(
            "osqp",
            accuracy={"eps_abs": QP_EPS_ABS, "eps_rel": 0.0, "polishing": True},
            sparse=True, time_limit_option="time_limit", warm_start=True, raw_status=_info_status,
            infeasible=frozenset({"primal infeasible", "primal infeasible inaccurate"}),
            fixed={"raise_error": False, "max_iter": 100_000},
        ),
        Backend(
            "clarabel",
            accuracy={"tol_feas": QP_EPS_ABS, "tol_gap_abs": QP_EPS_ABS, "tol_gap_rel": 0.0},
            sparse=True, time_limit_option="time_limit", warm_start=False,
            raw_status=lambda solution: str(solution.extras["status"]),
            infeasible=frozenset({"PrimalInfeasible", "AlmostPrimalInfeasible"}),
        ),
        Backend(
            "daqp",
            accuracy={"primal_tol": QP_EPS_ABS, "dual_tol": QP_EPS_ABS},
            sparse=False, time_limit_option="time_limit", warm_start=True, raw_status=_found,
            infeasible=frozenset(),
        ),
        Backend(
            "quadprog",
            accuracy={},
            sparse=False, time_limit_option=None, warm_start=False, raw_status=None,
            infeasible=frozenset({QUADPROG_INFEASIBLE}), direct=_quadprog,
        ),
        Backend(
            "piqp",
            accuracy=_RESIDUALS_AND_GAP,
            sparse=False, time_limit_option=None, warm_start=False, raw_status=_info_status,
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
    import qpsolvers

    backend = BACKENDS.get(name) if isinstance(name, str) else None
    if backend is not None and name in qpsolvers.available_solvers:
        return backend
    installed = ", ".join(installed_backends()) or "none"
    if backend is None:
        raise MethodError(f"unknown QP backend {name!r}; installed backends: {installed}")
    raise MethodError(f"QP backend {name!r} is not installed; installed backends: {installed}")


def check_time_limit(time_limit: float) -> None:
    """MethodError unless the per-solve time limit is a positive number of seconds."""
    if not time_limit > 0.0:
        raise MethodError(f"time_limit: must be > 0 seconds, got {time_limit}")


@dataclass
class LevelQP:
    """One QP in qpsolvers' form, dense numpy; absent constraints are None. ``infeasible``
    is set when the equality rows were proved inconsistent before any backend is called
    (hierarchy.independent_equalities); :func:`solve_level_qp` then calls none."""

    P: np.ndarray
    q: np.ndarray
    A: np.ndarray | None
    b: np.ndarray | None
    G: np.ndarray | None
    h: np.ndarray | None
    lb: np.ndarray
    ub: np.ndarray
    infeasible: bool = False

    def to_qpsolvers(self, sparse: bool) -> qpsolvers.Problem:
        """The qpsolvers problem, with CSC matrices when ``sparse``.

        The sparse backends (OSQP, Clarabel) take no box: the box is stacked under ``G``
        here, densely, as the rows ``-x <= -lb``, ``x <= ub`` that qpsolvers would add in
        sparse form at several times the cost; their ``z`` then ends with the multipliers
        of those rows (:func:`solve_level_qp` keeps G's).
        """
        import qpsolvers

        if not sparse:
            return qpsolvers.Problem(self.P, self.q, self.G, self.h, self.A, self.b, self.lb, self.ub)
        import scipy.sparse as spa

        eye = np.eye(self.q.size)
        G = np.vstack([M for M in (self.G, -eye, eye) if M is not None])
        h = np.concatenate([v for v in (self.h, -self.lb, self.ub) if v is not None])
        P, A = (None if M is None else spa.csc_matrix(M) for M in (self.P, self.A))
        return qpsolvers.Problem(P, self.q, spa.csc_matrix(G), h, A, self.b)

    @property
    def inequalities(self) -> int:
        """Number of rows of ``G``."""
        return 0 if self.G is None else self.G.shape[0]


@dataclass
class BackendResult:
    """What one backend solve gave, whatever happened.

    ``x`` is None unless ``status == "optimal"``; ``y``, ``z`` are the multipliers of
    ``A x = b`` and ``G x <= h`` in qpsolvers' sign convention (stationarity
    ``P x + q + A^T y + G^T z + z_box = 0``), and for an infeasible QP whatever the backend
    returned (a Farkas certificate for some). ``solve_time`` is the backend call itself,
    ``build_time`` the conversion to its format; ``raw_status`` is the backend's own word.
    """

    status: str
    x: np.ndarray | None = None
    y: np.ndarray | None = None
    z: np.ndarray | None = None
    solve_time: float = 0.0
    build_time: float = 0.0
    raw_status: str = ""


def _through_qpsolvers(backend: Backend, qp: LevelQP, time_limit: float, initvals: np.ndarray | None) -> BackendResult:
    """``qpsolvers.solve_problem`` of ``qp`` on ``backend``; never raises for a backend's failure.

    The warnings of the call are caught: a plain ``UserWarning`` is qpsolvers reporting the
    backend's status (kept in ``raw_status``), anything else (a format conversion, a
    deprecated option) is issued again to the caller.
    """
    import qpsolvers

    start = time.perf_counter()
    problem = qp.to_qpsolvers(backend.sparse)
    options = {**backend.fixed, **backend.accuracy}
    if backend.time_limit_option is not None:
        options[backend.time_limit_option] = time_limit
    build_time = time.perf_counter() - start
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            solution = qpsolvers.solve_problem(
                problem, solver=backend.name, initvals=initvals if backend.warm_start else None, **options
            )
        except Exception as exc:  # a backend that raises is a failed level, with its message
            solution = exc
    for warning in caught:
        if warning.category is not UserWarning:
            warnings.warn(warning.message, warning.category, stacklevel=4)
    if isinstance(solution, Exception):
        return BackendResult(status="failed", build_time=build_time,
                             raw_status=f"{type(solution).__name__}: {solution}",
                             solve_time=time.perf_counter() - start - build_time)
    raw = backend.raw_status(solution)
    solve_time = solution.solve_time or 0.0
    build_time += solution.build_time or 0.0
    if solution.found and solution.x is not None and np.isfinite(solution.x).all():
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
        z=solution.z if not backend.sparse or solution.z is None else solution.z[: qp.inequalities],
        solve_time=solve_time,
        build_time=build_time,
        raw_status=raw,
    )


def solve_level_qp(qp: LevelQP, backend: str, time_limit: float, initvals: np.ndarray | None = None) -> BackendResult:
    """Solve one level QP with ``backend`` (checked with :func:`check_backend` by the
    caller) within its own ``time_limit`` [s] where it has one; a warm start ``initvals``
    goes to the backends that take one."""
    if qp.infeasible:
        return BackendResult(status="infeasible", raw_status="presolve: inconsistent equality rows")
    spec = BACKENDS[backend]
    return (spec.direct or _through_qpsolvers)(spec, qp, time_limit, initvals)
