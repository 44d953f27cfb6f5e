"""The QP backends behind ``qp-cascade``, ``qp-lexls`` and ``daqp-hier``: one table, one call.

Every level of a QP hierarchy is one QP in the form of qpsolvers,

    minimize    1/2 x^T P x + q^T x
    subject to  A x = b,   G x <= h,   lb <= x <= ub,

solved by one backend through ``qpsolvers.solve_problem``. This module is the only place
that knows the backends:

- :data:`BACKENDS`, one row per backend: its accuracy options in its own names (all set
  to :data:`~sns_vs_qp.tolerances.QP_EPS_ABS`, qpbenchmark's mapping), the matrix format
  it takes (dense numpy or CSC, so that qpsolvers never converts and never warns), its
  time-limit option if it has one, whether it takes a warm start, and how it reports an
  infeasible QP.
- :func:`solve_level_qp` turns any outcome into a :class:`BackendResult` with a status,
  ``optimal``, ``infeasible``, ``failed`` or ``timeout``: a backend that raises, returns
  NaN, stops early or hangs never raises here.

The time limit has two layers. A backend with a time-limit option gets
:data:`~sns_vs_qp.tolerances.QP_TIME_LIMIT` through it. And, unless ``watchdog=False``,
every solve runs in a worker process that is killed when it overruns the limit by
:data:`~sns_vs_qp.tolerances.QP_WATCHDOG_GRACE` (the time to stop at its own limit), or
at the limit itself for a backend without one (proxqp: the watchdog is its time limit);
a C loop that never returns cannot be stopped from inside the process. The level is then
``timeout`` and the caller goes on, on a spare worker; a crash in a backend kills only
the worker and is a ``failed`` level. The backends' own clocks run inside the worker, so
the times reported are the same with and without the watchdog; the transfer to the
worker (about 0.5 ms a solve) is wall-clock time outside ``solve_time``. The worker is a fresh
interpreter talking over two pipes (POSIX), so it also runs under daemonic processes
(Dask, multiprocessing pools) and never re-imports the caller's script.
"""

from __future__ import annotations

import atexit
import os
import subprocess
import sys
import threading
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from multiprocessing.connection import Connection

import numpy as np
import qpsolvers
import scipy.sparse as spa

from ...errors import MethodError
from ...tolerances import QP_EPS_ABS, QP_TIME_LIMIT, QP_WATCHDOG_GRACE, QP_WORKER_STARTUP_LIMIT


@dataclass(frozen=True)
class Backend:
    """How one backend is called.

    Attributes
    ----------
    name : the qpsolvers name.
    accuracy : the options that set its accuracy, in its own names.
    sparse : True when it takes ``scipy.sparse`` CSC matrices, False for dense numpy.
    time_limit_option : the name of its wall-clock limit [s], or None when it has none
        (then only the watchdog stops it).
    warm_start : True when qpsolvers passes it a primal initial guess.
    raw_status : reads the backend's own status from a ``qpsolvers.Solution``.
    infeasible : the raw statuses that mean "primal infeasible".
    bounded : a solve in the caller's process always ends within about the time limit
        (its own time limit, or an algorithm whose iterations are few and bounded), so the
        benchmark runner may solve it there (``watchdog=False``); proxqp is not: it has no
        time limit, and its 10,000 iterations have taken 30 s on a level QP.
    fixed : other options passed on every call (not accuracy).
    """

    name: str
    accuracy: dict
    sparse: bool
    time_limit_option: str | None
    warm_start: bool
    raw_status: Callable[[qpsolvers.Solution], str]
    infeasible: frozenset
    bounded: bool = True
    fixed: dict = field(default_factory=dict)


def _info_status(solution: qpsolvers.Solution) -> str:
    """The status of proxqp, osqp and piqp: ``extras["info"].status`` (an enum or a string)."""
    status = solution.extras["info"].status
    return getattr(status, "name", str(status))


def _found(solution: qpsolvers.Solution) -> str:
    """DAQP and quadprog keep no status in the qpsolvers solution: found or not."""
    return "found" if solution.found else "not found"


#: proxqp and piqp name their residual and duality-gap tolerances alike.
_RESIDUALS_AND_GAP = {"eps_abs": QP_EPS_ABS, "eps_rel": 0.0, "check_duality_gap": True,
                      "eps_duality_gap_abs": QP_EPS_ABS, "eps_duality_gap_rel": 0.0}

#: One row per backend; the README's accuracy table is this table
#: (scripts/agreement_table.py prints it). quadprog (Goldfarb-Idnani, exact active set) has
#: no tolerance to set; OSQP's iteration cap is raised from its default 4000, too few for
#: 1e-9 with first-order steps, so that its time limit stops it instead.
BACKENDS: dict[str, Backend] = {
    b.name: b
    for b in (
        Backend(
            "proxqp",
            accuracy=_RESIDUALS_AND_GAP,
            sparse=False, time_limit_option=None, warm_start=True, raw_status=_info_status,
            infeasible=frozenset({"PROXQP_PRIMAL_INFEASIBLE"}),
            bounded=False,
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
            sparse=False, time_limit_option=None, warm_start=False, raw_status=_found,
            infeasible=frozenset({"not found"}),
        ),
        Backend(
            "piqp",
            accuracy=_RESIDUALS_AND_GAP,
            sparse=False, time_limit_option=None, warm_start=False, raw_status=_info_status,
            infeasible=frozenset({"PIQP_PRIMAL_INFEASIBLE"}),
        ),
    )
}

#: Status of a level QP (the per-level statuses in ``Solution.extras["levels"]``).
LEVEL_STATUSES = ("optimal", "infeasible", "failed", "timeout")


def installed_backends() -> list[str]:
    """The backends of :data:`BACKENDS` that qpsolvers finds installed, in table order."""
    return [name for name in BACKENDS if name in qpsolvers.available_solvers]


def check_backend(name: str) -> Backend:
    """The table row of backend ``name``; MethodError if it is unknown or not installed."""
    installed = ", ".join(installed_backends()) or "none"
    if name not in BACKENDS:
        raise MethodError(f"unknown QP backend {name!r}; installed backends: {installed}")
    if name not in qpsolvers.available_solvers:
        raise MethodError(f"QP backend {name!r} is not installed; installed backends: {installed}")
    return BACKENDS[name]


def check_time_limit(time_limit: float) -> None:
    """MethodError unless the per-solve time limit is a positive number of seconds."""
    if not time_limit > 0.0:
        raise MethodError(f"time_limit: must be > 0 seconds, got {time_limit}")


@dataclass
class LevelQP:
    """One QP in qpsolvers' form, dense numpy; absent constraints are None. ``infeasible``
    is set when the equality rows were proved inconsistent before any backend is called
    (qp_hierarchy.independent_equalities); :func:`solve_level_qp` then calls none."""

    P: np.ndarray
    q: np.ndarray
    A: np.ndarray | None
    b: np.ndarray | None
    G: np.ndarray | None
    h: np.ndarray | None
    lb: np.ndarray
    ub: np.ndarray
    infeasible: bool = False
    _converted: dict = field(default_factory=dict, repr=False, compare=False)

    def to_qpsolvers(self, sparse: bool) -> qpsolvers.Problem:
        """The qpsolvers problem, with CSC matrices when ``sparse``; made once per form (a
        QP asked again, as the benchmark's timing repeats do, is not converted again).

        The sparse backends (OSQP, Clarabel) take no box: the box is stacked under ``G``
        here, densely, as the rows ``-x <= -lb``, ``x <= ub`` that qpsolvers would add in
        sparse form at several times the cost; their ``z`` then ends with the multipliers
        of those rows (:func:`run_backend` keeps G's).
        """
        if sparse not in self._converted:
            self._converted[sparse] = self._convert(sparse)
        return self._converted[sparse]

    def _convert(self, sparse: bool) -> qpsolvers.Problem:
        if not sparse:
            return qpsolvers.Problem(self.P, self.q, self.G, self.h, self.A, self.b, self.lb, self.ub)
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
    ``build_time`` the conversion to its format; ``raw_status`` is the backend's own word;
    ``warnings`` are the warnings of the call that are not status reports, for the caller
    to re-issue.
    """

    status: str
    x: np.ndarray | None = None
    y: np.ndarray | None = None
    z: np.ndarray | None = None
    solve_time: float = 0.0
    build_time: float = 0.0
    raw_status: str = ""
    warnings: list = field(default_factory=list)


def run_backend(name: str, qp: LevelQP, time_limit: float, initvals: np.ndarray | None) -> BackendResult:
    """Solve ``qp`` with backend ``name`` in this process; never raises for a backend's failure.

    The warnings of the call are caught: a plain ``UserWarning`` is qpsolvers reporting the
    backend's status (kept in ``raw_status``), anything else (a format conversion, a
    deprecated option) is handed back in ``warnings`` to be re-issued by the caller.
    """
    backend = BACKENDS[name]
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
                problem, solver=name, initvals=initvals if backend.warm_start else None, **options
            )
        except Exception as exc:  # a backend that raises is a failed level, with its message
            return BackendResult(
                status="failed", build_time=build_time, raw_status=f"{type(exc).__name__}: {exc}",
                solve_time=time.perf_counter() - start - build_time,
            )
    passed_on = [(w.category, str(w.message)) for w in caught if w.category is not UserWarning]
    raw = backend.raw_status(solution)
    solve_time = solution.solve_time or 0.0
    build_time += solution.build_time or 0.0
    if solution.found and solution.x is not None and np.all(np.isfinite(solution.x)):
        status = "optimal"
    elif raw in backend.infeasible:
        status = "infeasible"
    elif solve_time >= time_limit:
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
        warnings=passed_on,
    )


def serve() -> None:
    """The worker process (``python -c`` of :data:`WORKER_COMMAND`): read ``(func, args)``
    requests on standard input, answer ``func(*args)`` on standard output, until the input
    closes (:func:`_serve`)."""
    _serve(os.dup(0), os.dup(1))


def _serve(request_fd: int, answer_fd: int) -> None:
    """Answer requests on ``request_fd`` to ``answer_fd`` until the requests close.

    The process's standard input and output go to the null device, because some backends
    print from C whatever their verbosity (OSQP's "Polishing not needed" notice)."""
    requests = Connection(request_fd, writable=False)
    answers = Connection(answer_fd, readable=False)
    null = os.open(os.devnull, os.O_RDWR)
    os.dup2(null, 0)
    os.dup2(null, 1)
    answers.send("ready")
    while True:
        try:
            func, args = requests.recv()
        except EOFError:
            return
        answers.send(func(*args))


#: The worker: a fresh interpreter (not a multiprocessing child, which a daemonic process
#: such as a Dask worker may not start, and which would re-import the caller's script).
WORKER_COMMAND = "from sns_vs_qp.methods.qp.backends import serve; serve()"


class WorkerLost(Exception):
    """The watchdog's worker did not answer: it overran its deadline (``timed_out``) or died."""

    def __init__(self, message: str, timed_out: bool):
        super().__init__(message)
        self.timed_out = timed_out


@dataclass
class _Forked:
    """A worker forked from this process: the part of ``subprocess.Popen`` the watchdog uses."""

    def __init__(self, pid: int):
        self.pid = pid
        self.returncode = None

    def poll(self) -> int | None:
        if self.returncode is None and os.waitpid(self.pid, os.WNOHANG)[0] == self.pid:
            self.returncode = -1
        return self.returncode

    def kill(self) -> None:
        if self.returncode is None:
            os.kill(self.pid, 9)

    def wait(self) -> None:
        if self.returncode is None:
            os.waitpid(self.pid, 0)
            self.returncode = -1


@dataclass
class _Worker:
    """One worker process and the two ends of its pipes."""

    process: subprocess.Popen | _Forked
    send: Connection
    recv: Connection
    ready: bool = False

    @classmethod
    def spawn(cls) -> _Worker:
        """Start a worker; it says "ready" once it has imported the backends.

        A process with no other thread (a chunk worker of the benchmark runner, which has
        every backend imported) forks: the worker is ready at once, where a new
        interpreter spends most of a second importing them; any other starts one."""
        request_r, request_w = os.pipe()
        answer_r, answer_w = os.pipe()
        if threading.active_count() == 1 and hasattr(os, "fork"):
            pid = os.fork()
            if pid == 0:  # the worker: only its two descriptors and the standard ones stay open
                try:
                    low, high = sorted((request_r, answer_w))
                    os.closerange(3, low)
                    os.closerange(low + 1, high)
                    os.closerange(high + 1, os.sysconf("SC_OPEN_MAX"))
                    _serve(request_r, answer_w)
                finally:
                    os._exit(0)  # never the parent's exit handlers
            process = _Forked(pid)
        else:
            env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
            process = subprocess.Popen([sys.executable, "-c", WORKER_COMMAND], stdin=request_r, stdout=answer_w,
                                       env=env)
        os.close(request_r)
        os.close(answer_w)
        return cls(process, Connection(request_w, readable=False), Connection(answer_r, writable=False))

    def wait_ready(self) -> None:
        if not self.ready:
            if not (self.recv.poll(QP_WORKER_STARTUP_LIMIT) and _received(self.recv) == "ready"):
                self.kill()
                raise MethodError(f"the QP watchdog's worker did not start: {sys.executable} -c {WORKER_COMMAND!r}")
            self.ready = True

    def kill(self) -> None:
        self.process.kill()
        self.process.wait()
        self.send.close()
        self.recv.close()


class Watchdog:
    """One worker process that runs calls and is killed when one overruns.

    ``run(func, args, deadline)`` returns ``func(*args)`` (``func`` importable by name,
    its arguments and answer picklable) or raises :class:`WorkerLost` when the worker did
    not answer within ``deadline`` seconds or died (a crash in a backend). The worker is
    then killed, as it is when the caller is interrupted mid-call (its answer would come
    late), and the next call goes to a spare: after the first loss one more worker is
    kept started, so that a loss never waits for a new interpreter to import the backends
    (about a second). ``call`` is ``run`` for backend solves: a lost worker is a
    ``timeout`` or ``failed`` :class:`BackendResult`. Workers import this package from the
    caller's ``sys.path``.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._worker: _Worker | None = None
        self._spare: _Worker | None = None
        self._keep_spare = False

    def _active(self) -> _Worker:
        if self._worker is not None and self._worker.process.poll() is not None:
            self._lose()
        if self._worker is None:
            if os.name != "posix":
                raise MethodError("the QP watchdog needs a POSIX system; pass watchdog=False to solve in this process")
            self._worker, self._spare = self._spare or _Worker.spawn(), None
            if self._keep_spare:
                self._spare = _Worker.spawn()
        self._worker.wait_ready()
        return self._worker

    def _lose(self) -> None:
        """Kill the active worker; from now on keep a spare started."""
        self._worker.kill()
        self._worker = None
        self._keep_spare = True
        if self._spare is None:
            self._spare = _Worker.spawn()

    def close(self) -> None:
        """Stop the workers, if any (at exit: they would outlive the caller's last solve)."""
        with self._lock:
            for worker in (self._worker, self._spare):
                if worker is not None:
                    worker.kill()
            self._worker = self._spare = None

    def run(self, func: Callable, args: tuple, deadline: float):
        with self._lock:
            worker = self._active()
            try:
                worker.send.send((func, args))
                if not worker.recv.poll(deadline):
                    self._lose()
                    raise WorkerLost(f"killed by the watchdog after {deadline:g} s", timed_out=True)
                answer = _received(worker.recv)
            except BrokenPipeError:
                answer = None
            except WorkerLost:
                raise
            except BaseException:
                self._lose()
                raise
            if answer is None:
                self._lose()
                raise WorkerLost("the worker process died", timed_out=False)
            return answer

    def call(self, func: Callable, args: tuple, deadline: float) -> BackendResult:
        try:
            return self.run(func, args, deadline)
        except WorkerLost as lost:
            if lost.timed_out:
                return BackendResult(status="timeout", solve_time=deadline, raw_status=str(lost))
            return BackendResult(status="failed", raw_status=f"{lost} in the backend")


def _received(conn):
    """The next message on ``conn``, or None when the other end died."""
    try:
        return conn.recv()
    except (EOFError, OSError):
        return None


_WATCHDOG = Watchdog()
atexit.register(_WATCHDOG.close)


def run_watched(func: Callable, args: tuple, deadline: float):
    """``func(*args)`` in the watchdog's worker (:class:`Watchdog.run`): its answer, or
    :class:`WorkerLost` after ``deadline`` seconds or when the worker died."""
    return _WATCHDOG.run(func, args, deadline)


def watchdog_grace(backend: str) -> float:
    """How long past the time limit the watchdog waits for a solve of ``backend``: the time
    to stop at its own limit, 0 for a backend without one (proxqp: the watchdog is its limit)."""
    return QP_WATCHDOG_GRACE if BACKENDS[backend].time_limit_option else 0.0


def guarded_call(
    func: Callable[..., BackendResult], args: tuple, time_limit: float, watchdog: bool, grace: float = QP_WATCHDOG_GRACE
) -> BackendResult:
    """``func(*args)`` under the time limit: in the watchdog's worker, killed after
    ``time_limit + grace`` seconds (the grace lets a backend stop at its own time limit),
    or here when ``watchdog`` is False. Re-issues the warnings the call handed back."""
    result = _WATCHDOG.call(func, args, time_limit + grace) if watchdog else func(*args)
    for category, message in result.warnings:
        warnings.warn(message, category, stacklevel=3)
    return result


def solve_level_qp(
    qp: LevelQP,
    backend: str,
    time_limit: float = QP_TIME_LIMIT,
    initvals: np.ndarray | None = None,
    watchdog: bool = True,
) -> BackendResult:
    """Solve one level QP with ``backend`` (checked with :func:`check_backend` by the
    caller) under ``time_limit`` seconds; a warm start ``initvals`` goes to the backends
    that take one."""
    if qp.infeasible:
        return BackendResult(status="infeasible", raw_status="presolve: inconsistent equality rows")
    return guarded_call(run_backend, (backend, qp, time_limit, initvals), time_limit, watchdog, watchdog_grace(backend))
