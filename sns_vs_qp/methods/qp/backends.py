"""The QP backends behind ``qp-cascade``, ``qp-lexls`` and ``daqp-hier``: one table, one call.

Every level of a QP hierarchy is one QP (:class:`LevelQP`), ::

    minimize    1/2 x^T P x + q^T x
    subject to  A x = b,   c_lower <= C x <= c_upper,   lb <= x <= ub,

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

A backend goes through ``qpsolvers.solve_problem``, the two-sided rows as ``G = [C; -C]``,
except three called through their own API: quadprog's ``solve_qp``, because on the small
level QPs of a hierarchy qpsolvers' checks and conversions cost more than quadprog's solve
(docs/speed.md); proxqp's dense ``QP``, because qpsolvers' call of it cannot cap its inner
iterations; and ``daqp.solve``, because qpsolvers keeps none of DAQP's exit flag (an
infeasible QP would read as a failure) and ignores a warm start. proxqp and DAQP take the
two-sided rows as they are.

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
import math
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

#: DAQP's exit flags (https://darnstrom.github.io/daqp/parameters, ``DAQP_EXIT_*``): 1
#: optimal, 2 soft optimal (a hierarchy's usual answer), -1 infeasible, -7 time limit;
#: the other negatives (cycling, unbounded, iteration limit, non-convex, overdetermined
#: initial set, unsupported) are failures. These: the solved ones.
DAQP_SOLVED = (1, 2)
#: DAQP's exit flag of an infeasible QP.
DAQP_INFEASIBLE = -1
#: DAQP's exit flag of a QP stopped by its time limit.
DAQP_TIME_LIMIT = -7

#: DAQP's infinity: a bound beyond it is no bound.
DAQP_INF = 1e30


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
        own API called instead of qpsolvers (quadprog, proxqp, daqp: module docstring), or None.
    active_set : True for an exact active set (quadprog, DAQP), whose answer is the optimum
        on its active set already; the others' answers are polished (polish.py).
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
    active_set: bool = False


def _info_status(solution: qpsolvers.Solution) -> str:
    """The status of osqp and piqp: ``extras["info"].status`` (an enum or a string)."""
    status = solution.extras["info"].status
    return getattr(status, "name", str(status))


@dataclass
class LevelQP:
    """One level QP (module docstring), dense numpy; absent constraints are None.

    ``C x`` in ``[c_lower, c_upper]`` are two-sided rows with finite sides; the bounds
    ``lb``, ``ub`` may be infinite. ``infeasible`` is set when the equality rows were proved
    inconsistent before any backend is called (presolve.independent_equalities);
    :func:`solve_level_qp` then calls none.
    """

    P: np.ndarray
    q: np.ndarray
    A: np.ndarray | None
    b: np.ndarray | None
    C: np.ndarray | None
    c_lower: np.ndarray | None
    c_upper: np.ndarray | None
    lb: np.ndarray
    ub: np.ndarray
    infeasible: bool = False

    @property
    def equalities(self) -> int:
        """Number of rows of ``A``."""
        return 0 if self.A is None else len(self.A)

    @property
    def rows(self) -> int:
        """Number of two-sided rows ``C``."""
        return 0 if self.C is None else len(self.C)

    def one_sided(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """``G x <= h`` for the two-sided rows: ``G = [C; -C]``, ``h = [c_upper; -c_lower]``."""
        if self.C is None:
            return None, None
        assert self.c_lower is not None and self.c_upper is not None  # given with C
        return np.vstack([self.C, -self.C]), np.concatenate([self.c_upper, -self.c_lower])

    def to_qpsolvers(self, sparse: bool) -> qpsolvers.Problem:
        """The qpsolvers problem, with CSC matrices when ``sparse``.

        The sparse backends (OSQP, Clarabel) take no box: the finite bounds are stacked
        under ``G`` here, densely, as the rows ``-x <= -lb``, ``x <= ub`` that qpsolvers would
        add in sparse form at several times the cost; their ``z`` then ends with the
        multipliers of those rows (:func:`split_rows` keeps C's).
        """
        import qpsolvers

        G, h = self.one_sided()
        if not sparse:
            return qpsolvers.Problem(self.P, self.q, G, h, self.A, self.b, self.lb, self.ub)
        import scipy.sparse as spa

        eye = np.eye(self.q.size)
        low, up = np.isfinite(self.lb), np.isfinite(self.ub)
        G = np.vstack([M for M in (G, -eye[low], eye[up]) if M is not None])
        h = np.concatenate([v for v in (h, -self.lb[low], self.ub[up]) if v is not None])
        P, A = (None if M is None else spa.csc_matrix(M) for M in (self.P, self.A))
        return qpsolvers.Problem(P, self.q, spa.csc_matrix(G), h, A, self.b)

    def bound_multipliers(self, z: np.ndarray | None) -> np.ndarray | None:
        """The multipliers of the bounds, from those of the sparse backends' ``G`` of
        :meth:`to_qpsolvers` (the rows ``-x <= -lb`` and ``x <= ub`` after ``C``'s)."""
        if z is None:
            return None
        low, up = np.isfinite(self.lb), np.isfinite(self.ub)
        at, n_low = 2 * self.rows, int(np.count_nonzero(low))
        z_box = np.zeros(len(self.q))
        z_box[low] -= z[at : at + n_low]
        z_box[up] += z[at + n_low :]
        return z_box

    def split_rows(self, z: np.ndarray | None) -> np.ndarray | None:
        """The multipliers of the two-sided rows, ``z_upper - z_lower``, from those of
        :meth:`one_sided`'s ``G`` (and whatever follows it)."""
        if z is None or self.C is None:
            return None
        m = self.rows
        return z[:m] - z[m : 2 * m]


@dataclass
class BackendResult:
    """What one backend solve gave, whatever happened.

    ``x`` is None unless ``status == "optimal"``; ``y``, ``z``, ``z_box`` are the
    multipliers of ``A x = b``, of the two-sided rows ``C x`` and of the bounds (positive
    where the upper side holds, negative where the lower side does), stationarity
    ``P x + q + A^T y + C^T z + z_box = 0``, and for an infeasible QP whatever the backend
    returned (a Farkas certificate for some). ``solve_time`` is the backend call itself,
    ``build_time`` the conversion to its format (and the polish); ``raw_status`` is the
    backend's own word; ``polished`` says whether ``x`` is the polished one (polish.py).
    """

    status: str
    x: np.ndarray | None = None
    y: np.ndarray | None = None
    z: np.ndarray | None = None
    z_box: np.ndarray | None = None
    solve_time: float = 0.0
    build_time: float = 0.0
    raw_status: str = ""
    polished: bool = False


def all_finite(x: np.ndarray) -> bool:
    """Whether every entry of ``x`` is finite: its sum is (the usual case; in Python floats,
    cheaper than numpy's for a few entries), else entry by entry."""
    return math.isfinite(sum(x.tolist())) or bool(np.isfinite(x).all())


@functools.lru_cache(maxsize=32)
def _box_rows(n: int) -> np.ndarray:
    """``[I; -I]``, quadprog's rows of a box of n variables (read only, copied into R)."""
    rows = np.vstack([np.eye(n), -np.eye(n)])
    rows.flags.writeable = False
    return rows


def _quadprog(backend: Backend, qp: LevelQP, time_limit: float, initvals: np.ndarray | None) -> BackendResult:
    """``quadprog.solve_qp`` of ``qp``: ``min 1/2 x^T P x - a^T x`` s.t. ``R x >= r``, the
    first ``meq`` rows equalities, with ``R = [-A; -G; I; -I]``, ``r = -[b; h; -lb; ub]``
    (``G``, ``h`` of :meth:`LevelQP.one_sided`) as qpsolvers builds them, the infinite
    bounds left out, and its multipliers split back into ``y`` and ``z``. quadprog says
    "infeasible" (and "not positive definite") only by raising a ValueError."""
    import quadprog

    start = time.perf_counter()
    n, meq, m = len(qp.q), qp.equalities, qp.rows
    # the usual case, every bound finite (ub - lb sums to +inf otherwise): the rows [I; -I] cached per size
    bounded = math.isfinite(sum(qp.ub.tolist()) - sum(qp.lb.tolist()))
    if bounded:
        n_low = n_up = n
    else:
        low, up = np.isfinite(qp.lb), np.isfinite(qp.ub)
        n_low, n_up = int(np.count_nonzero(low)), int(np.count_nonzero(up))
    at = meq + 2 * m
    rows = np.empty((at + n_low + n_up, n))  # R, row by row
    c = np.empty(len(rows))
    if meq:
        assert qp.A is not None and qp.b is not None  # meq = len(A)
        np.negative(qp.A, out=rows[:meq])
        np.negative(qp.b, out=c[:meq])
    if m:  # -G x >= -h with G = [C; -C], h = [c_upper; -c_lower] (LevelQP.one_sided)
        assert qp.C is not None and qp.c_lower is not None and qp.c_upper is not None  # m = len(C)
        np.negative(qp.C, out=rows[meq : meq + m])
        rows[meq + m : at] = qp.C
        np.negative(qp.c_upper, out=c[meq : meq + m])
        c[meq + m : at] = qp.c_lower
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
                         z=qp.split_rows(multipliers[meq:]), z_box=z_box, solve_time=end - solve_start,
                         build_time=solve_start - start, raw_status="found" if found else "found, not finite")


def _proxqp(backend: Backend, qp: LevelQP, time_limit: float, initvals: np.ndarray | None) -> BackendResult:
    """proxqp's dense ``QP`` object on ``qp``, ``l <= C' x <= u`` with ``C' = [C; I]``,
    ``l = [c_lower; lb]``, ``u = [c_upper; ub]``, its settings from the table (accuracy, and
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
                         z_box=results.z[m:], solve_time=end - solve_start, build_time=solve_start - start,
                         raw_status=raw)


def daqp_call(H, f, A, bupper, blower, sense, time_limit: float, primal_start, **options) -> BackendResult:
    """One ``daqp.solve`` with the table's accuracy and ``time_limit``, its exit flag mapped
    to a status (:data:`DAQP_SOLVED`, :data:`DAQP_INFEASIBLE`, :data:`DAQP_TIME_LIMIT`, else
    failed); never raises. ``y`` holds all of DAQP's multipliers (simple bounds first) when
    solved: on other exits DAQP leaves them unset."""
    import daqp

    start = time.perf_counter()
    try:
        x, _, exitflag, info = daqp.solve(H, f, A, bupper, blower, sense, primal_start=primal_start,
                                          time_limit=time_limit, **BACKENDS["daqp"].accuracy,
                                          **BACKENDS["daqp"].fixed, **options)
    except Exception as exc:  # a backend that raises is a failed solve, with its message
        return BackendResult(status="failed", raw_status=f"{type(exc).__name__}: {exc}",
                             solve_time=time.perf_counter() - start)
    solve_time = time.perf_counter() - start
    solved = exitflag in DAQP_SOLVED and all_finite(x)
    status = "optimal" if solved else {DAQP_INFEASIBLE: "infeasible", DAQP_TIME_LIMIT: "timeout"}.get(
        exitflag, "failed")
    return BackendResult(status=status, x=np.asarray(x) if solved else None, y=info["lam"] if solved else None,
                         solve_time=solve_time, raw_status=f"exitflag {exitflag}, {info['iterations']} iterations")


def _daqp(backend: Backend, qp: LevelQP, time_limit: float, initvals: np.ndarray | None) -> BackendResult:
    """``daqp.solve`` of ``qp``: the bounds as DAQP's simple bounds (infinite ones at
    :data:`DAQP_INF`), then the two-sided rows, then the equalities (sense 5, active and
    immutable), warm-started at ``initvals``."""
    start = time.perf_counter()
    n, m, meq = len(qp.q), qp.rows, qp.equalities
    A: np.ndarray | None
    if m and meq:
        assert qp.C is not None and qp.A is not None  # m = len(C), meq = len(A)
        A = np.concatenate((qp.C, qp.A))
    else:
        A = qp.C if not meq else qp.A
    if A is None:
        A = np.empty((0, n))
    upper = np.concatenate([v for v in (qp.ub, qp.c_upper, qp.b) if v is not None])
    lower = np.concatenate([v for v in (qp.lb, qp.c_lower, qp.b) if v is not None])
    bounds = qp.lb.tolist() + qp.ub.tolist()
    if not -DAQP_INF <= min(bounds, default=0.0) or not max(bounds, default=0.0) <= DAQP_INF:  # an infinite one
        np.clip(upper[:n], -DAQP_INF, DAQP_INF, out=upper[:n])
        np.clip(lower[:n], -DAQP_INF, DAQP_INF, out=lower[:n])
    sense = np.zeros(n + m + meq, dtype=np.intc)
    sense[n + m :] = 5
    build_time = time.perf_counter() - start
    result = daqp_call(qp.P, qp.q, A, upper, lower, sense, time_limit, initvals)
    result.build_time = build_time
    if result.y is not None:
        lam = result.y
        result.y, result.z, result.z_box = lam[n + m :], lam[n : n + m] if m else None, lam[:n]
    return result


def _osqp(backend: Backend, qp: LevelQP, time_limit: float, initvals: np.ndarray | None) -> BackendResult:
    """OSQP's own ``OSQP`` object on ``qp``, ``l <= A' x <= u`` with ``A' = [A; C; I]``,
    ``l = [b; c_lower; lb]``, ``u = [b; c_upper; ub]`` (CSC, the upper triangle of ``P``),
    its settings from the table, warm-started at ``initvals``; for an infeasible QP its
    certificate is returned as the multipliers."""
    import osqp
    import scipy.sparse as spa

    start = time.perf_counter()
    n, m, meq = len(qp.q), qp.rows, qp.equalities
    rows = np.vstack([M for M in (qp.A, qp.C, np.eye(n)) if M is not None])
    lower = np.concatenate([v for v in (qp.b, qp.c_lower, qp.lb) if v is not None])
    upper = np.concatenate([v for v in (qp.b, qp.c_upper, qp.ub) if v is not None])
    solver = osqp.OSQP()
    solver.setup(P=spa.triu(qp.P, format="csc"), q=qp.q, A=spa.csc_matrix(rows), l=lower, u=upper, verbose=False,
                 time_limit=time_limit, **backend.accuracy, **backend.fixed)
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
                         z_box=y[meq + m :], solve_time=end - solve_start, build_time=solve_start - start,
                         raw_status=raw)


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
        z_box=qp.bound_multipliers(solution.z) if backend.sparse else solution.z_box,
        solve_time=solve_time,
        build_time=build_time,
        raw_status=raw,
    )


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
            fixed={"max_iter": PROXQP_MAX_ITER, "max_iter_in": PROXQP_MAX_ITER_IN}, direct=_proxqp,
        ),
        Backend(
            "osqp",
            accuracy={"eps_abs": QP_EPS_ABS, "eps_rel": 0.0, "eps_prim_inf": QP_EPS_ABS, "eps_dual_inf": QP_EPS_ABS,
                      "polishing": True},
            sparse=True, time_limit_option="time_limit", warm_start=True, raw_status=None,
            infeasible=frozenset({"primal infeasible", "primal infeasible inaccurate"}),
            fixed={"max_iter": 100_000}, direct=_osqp,
        ),
        Backend(
            "clarabel",
            accuracy={"tol_feas": QP_EPS_ABS, "tol_gap_abs": QP_EPS_ABS, "tol_gap_rel": 0.0,
                      "tol_infeas_abs": QP_EPS_ABS, "tol_infeas_rel": QP_EPS_ABS},
            sparse=True, time_limit_option="time_limit", warm_start=False,
            raw_status=lambda solution: str(solution.extras["status"]),
            infeasible=frozenset({"PrimalInfeasible", "AlmostPrimalInfeasible"}),
        ),
        Backend(
            "daqp",
            accuracy={"primal_tol": QP_EPS_ABS, "dual_tol": QP_EPS_ABS},
            sparse=False, time_limit_option="time_limit", warm_start=True, raw_status=None,
            infeasible=frozenset(), direct=_daqp, active_set=True,  # its exit flag says it (daqp_call)
        ),
        Backend(
            "quadprog",
            accuracy={},
            sparse=False, time_limit_option=None, warm_start=False, raw_status=None,
            infeasible=frozenset({QUADPROG_INFEASIBLE}), direct=_quadprog, active_set=True,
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


def solve_level_qp(qp: LevelQP, backend: str, time_limit: float, initvals: np.ndarray | None = None) -> BackendResult:
    """Solve one level QP with ``backend`` (checked with :func:`check_backend` by the
    caller) within its own ``time_limit`` [s] where it has one; a warm start ``initvals``
    goes to the backends that take one."""
    if qp.infeasible:
        return BackendResult(status="infeasible", raw_status="presolve: inconsistent equality rows")
    spec = BACKENDS[backend]
    result = (spec.direct or _through_qpsolvers)(spec, qp, time_limit, initvals)
    if result.status == "optimal" and not spec.active_set:
        from .polish import polish  # polish.py builds on this module

        start = time.perf_counter()
        result.polished = polish(qp, result)
        result.build_time += time.perf_counter() - start
    return result
