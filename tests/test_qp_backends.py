"""The QP backend table and call (issue 3): options, formats, statuses, time limits, errors.

Warnings are errors here: a dense-to-sparse conversion, a deprecated option name or a
status report that escapes the backend call fails the test.
"""

import os
import time

import clarabel
import numpy as np
import piqp
import pytest
import qpsolvers
from helpers import make_problem

from sns_vs_qp import MethodError, solve
from sns_vs_qp.methods.qp.backends import (
    BACKENDS,
    LevelQP,
    Watchdog,
    check_backend,
    guarded_call,
    installed_backends,
    run_backend,
    solve_level_qp,
)
from sns_vs_qp.tolerances import QP_EPS_ABS, QP_WATCHDOG_GRACE

pytestmark = pytest.mark.filterwarnings("error")

BACKEND_NAMES = list(BACKENDS)
QP_METHODS = ("qp-cascade", "qp-lexls")


def _qp(rhs: float) -> LevelQP:
    """min |x|^2 / 2 s.t. x1 + x2 = rhs, |x| <= 1: optimal for rhs = 1, infeasible for rhs = 5."""
    return LevelQP(P=np.eye(2), q=np.zeros(2), A=np.array([[1.0, 1.0]]), b=np.array([rhs]),
                   G=None, h=None, lb=-np.ones(2), ub=np.ones(2))


def test_every_backend_of_the_table_is_installed():
    assert installed_backends() == BACKEND_NAMES == ["proxqp", "osqp", "clarabel", "daqp", "quadprog", "piqp"]


@pytest.mark.parametrize("backend", BACKEND_NAMES)
def test_each_backend_solves_at_its_stated_accuracy_without_warnings(backend):
    for watchdog in (False, True):
        result = solve_level_qp(_qp(1.0), backend, watchdog=watchdog)
        assert result.status == "optimal", result.raw_status
        assert np.allclose(result.x, [0.5, 0.5], atol=1e-7)
        assert result.solve_time > 0.0 and result.build_time > 0.0


@pytest.mark.parametrize("backend", BACKEND_NAMES)
def test_an_infeasible_qp_is_a_status_not_an_exception(backend):
    result = solve_level_qp(_qp(5.0), backend)
    # DAQP through qpsolvers says only "not found": an infeasible QP reads as failed
    assert result.status == ("failed" if backend == "daqp" else "infeasible"), result.raw_status
    assert result.x is None


def test_the_accuracy_options_are_real_option_names():
    """piqp and clarabel take settings by setattr: a misspelt name would pass silently."""
    for name, settings in (("piqp", piqp.DenseSolver().settings), ("clarabel", clarabel.DefaultSettings())):
        for option, value in BACKENDS[name].accuracy.items():
            assert hasattr(settings, option), (name, option)
            assert value in (0.0, QP_EPS_ABS, True)
    for backend in BACKENDS.values():
        assert set(backend.accuracy.values()) <= {0.0, QP_EPS_ABS, True}, backend.name


def test_matrices_go_in_the_format_each_backend_wants():
    for backend in BACKENDS.values():
        problem = _qp(1.0).to_qpsolvers(backend.sparse)
        assert problem.has_sparse == backend.sparse, backend.name


@pytest.mark.parametrize("method", QP_METHODS)
def test_an_unknown_backend_lists_the_installed_ones(method):
    p = make_problem([([1.0, 0.0], 0.5)], -np.ones(2), np.ones(2))
    with pytest.raises(MethodError, match="unknown QP backend 'highs'.*proxqp, osqp, clarabel, daqp, quadprog, piqp"):
        solve(p, method, backend="highs")


def test_a_backend_that_is_not_installed_lists_the_installed_ones(monkeypatch):
    monkeypatch.setattr(qpsolvers, "available_solvers", [b for b in qpsolvers.available_solvers if b != "piqp"])
    with pytest.raises(MethodError, match="'piqp' is not installed; installed backends: proxqp, osqp, clarabel, daqp"):
        check_backend("piqp")
    monkeypatch.setattr(qpsolvers, "available_solvers", [b for b in qpsolvers.available_solvers if b != "daqp"])
    p = make_problem([([1.0, 0.0], 0.5)], -np.ones(2), np.ones(2))
    with pytest.raises(MethodError, match="'daqp' is not installed"):
        solve(p, "daqp-hier")


def test_a_hung_call_is_killed_and_the_next_one_runs():
    start = time.perf_counter()
    result = guarded_call(time.sleep, (60.0,), time_limit=0.05, watchdog=True)
    waited = time.perf_counter() - start
    assert result.status == "timeout" and "killed by the watchdog" in result.raw_status
    assert waited < 0.05 + QP_WATCHDOG_GRACE + 5.0
    assert solve_level_qp(_qp(1.0), "quadprog").status == "optimal"


def test_after_a_loss_a_spare_worker_takes_the_next_call():
    watchdog = Watchdog()
    try:
        assert watchdog.call(time.sleep, (60.0,), 0.05).status == "timeout"
        spare = watchdog._spare
        assert spare is not None  # started at the loss, while the caller goes on
        assert watchdog.run(os.getpid, (), 30.0) == spare.process.pid
        assert watchdog._spare is not None and watchdog._spare is not spare  # and replaced
    finally:
        watchdog.close()


#: A fresh interpreter (one thread, unlike this test process after the Dask and joblib tests).
FORKED_WORKER = """
import os
import numpy as np
from sns_vs_qp.methods.qp.backends import LevelQP, Watchdog, _Forked, run_backend
qp = LevelQP(np.eye(2), np.zeros(2), np.ones((1, 2)), np.ones(1), None, None, -np.ones(2), np.ones(2))
w = Watchdog()
assert w.run(os.getppid, (), 30.0) == os.getpid() and isinstance(w._worker.process, _Forked)
assert w.call(run_backend, ("quadprog", qp, 1.0, None), 30.0).status == "optimal"
w.close()
"""


def test_a_single_threaded_owner_forks_its_workers():
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", FORKED_WORKER], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr


def test_an_owner_with_threads_starts_its_workers_afresh():
    import subprocess
    import threading

    stop = threading.Event()
    extra = threading.Thread(target=stop.wait)
    extra.start()
    watchdog = Watchdog()
    try:
        assert watchdog.run(os.getppid, (), 30.0) == os.getpid()
        assert isinstance(watchdog._worker.process, subprocess.Popen)
        assert watchdog.call(run_backend, ("quadprog", _qp(1.0), 1.0, None), 30.0).status == "optimal"
    finally:
        watchdog.close()
        stop.set()


def test_a_crash_in_the_worker_is_a_failed_solve_and_the_next_one_runs():
    result = guarded_call(os._exit, (3,), time_limit=1.0, watchdog=True)
    assert result.status == "failed" and "died" in result.raw_status
    assert solve_level_qp(_qp(1.0), "quadprog").status == "optimal"


@pytest.mark.parametrize("backend", ["osqp", "clarabel"])
def test_a_backend_time_limit_is_a_timeout_status(backend):
    p = make_problem([([1.0, 0.0], 0.5), ([0.0, 1.0], 0.5)], -np.ones(2), np.ones(2))
    sol = solve(p, "qp-cascade", backend=backend, time_limit=1e-9)
    assert sol.status == "timeout"
    assert [level["status"] for level in sol.extras["levels"]] == ["timeout", "timeout"]
    assert np.array_equal(sol.scales, [0.0, 0.0])
