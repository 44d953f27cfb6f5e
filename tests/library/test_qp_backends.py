"""The QP backend table and call: options, formats, statuses, time limits, iteration caps,
the backends called through their own API against qpsolvers' conversion, errors.

Warnings are errors here: a dense-to-sparse conversion, a deprecated option name or a
status report that escapes the backend call fails the test.
"""

import pickle
import warnings
from dataclasses import replace

import clarabel
import numpy as np
import piqp
import pytest
import qpsolvers
from helpers import make_problem
from proxsuite import proxqp

from sns_vs_qp import MethodError, Solution, solve
from sns_vs_qp.methods.qp import one_qp_per_level
from sns_vs_qp.methods.qp.backends import (
    BACKENDS,
    DAQP_INFEASIBLE,
    Kept,
    LevelQP,
    check_backend,
    installed_backends,
    solve_level_qp,
)
from sns_vs_qp.methods.qp.frozen import Frozen
from sns_vs_qp.methods.qp.level_loop import kept_object
from sns_vs_qp.methods.qp.level_qp import level_qp
from sns_vs_qp.methods.qp.unit_size import UnitProblem
from sns_vs_qp.problem_sets import make_set
from sns_vs_qp.tolerances import QP_EPS_ABS, QP_TIME_LIMIT

pytestmark = pytest.mark.filterwarnings("error")

BACKEND_NAMES = list(BACKENDS)
QP_METHODS = ("qp-cascade", "qp-lexls")


def _qp(rhs: float, rows: bool = False) -> LevelQP:
    """min |x|^2 / 2 s.t. x1 + x2 = rhs, |x| <= 1: optimal for rhs = 1, infeasible for rhs = 5;
    with ``rows``, ``-1 <= x1 - x2 <= 1`` too (inactive at the optimum, its multiplier 0)."""
    C = np.array([[1.0, -1.0]]) if rows else None
    side = np.ones(1) if rows else None
    return LevelQP(P=np.eye(2), q=np.zeros(2), A=np.array([[1.0, 1.0]]), b=np.array([rhs]),
                   C=C, c_lower=None if side is None else -side, c_upper=side, lb=-np.ones(2), ub=np.ones(2))


def test_every_backend_of_the_table_is_installed():
    assert installed_backends() == BACKEND_NAMES == ["proxqp", "osqp", "clarabel", "daqp", "quadprog", "piqp"]


@pytest.mark.parametrize("rows", [False, True])
@pytest.mark.parametrize("backend", BACKEND_NAMES)
def test_each_backend_solves_at_its_stated_accuracy_without_warnings(backend, rows):
    result = solve_level_qp(_qp(1.0, rows), backend, QP_TIME_LIMIT)
    assert result.status == "optimal", result.raw_status
    assert np.allclose(result.x, [0.5, 0.5], atol=1e-7)
    assert result.solve_time > 0.0 and result.build_time > 0.0
    # the multipliers in one convention: P x + q + A^T y + C^T z + z_box = 0, the box inactive
    assert result.y == pytest.approx([-0.5], abs=1e-6)
    if rows:
        assert result.z == pytest.approx([0.0], abs=1e-6)


@pytest.mark.parametrize("backend", [b for b in BACKEND_NAMES if not BACKENDS[b].active_set])
def test_the_polish_gives_the_optimum_on_the_active_set_to_round_off(backend):
    """min 1/2 |x|^2 - 2 (x_1 + x_2) over the box [-1, 1]^2 and x_1 - x_2 in [-1, 1]: the
    optimum (1, 1) on the upper bounds, multipliers 1; the backends alone stop at their
    tolerance of it (polish.py)."""
    qp = LevelQP(P=np.eye(2), q=-2.0 * np.ones(2), A=None, b=None, C=np.array([[1.0, -1.0]]),
                 c_lower=-np.ones(1), c_upper=np.ones(1), lb=-np.ones(2), ub=np.ones(2))
    result = solve_level_qp(qp, backend, QP_TIME_LIMIT)
    assert result.status == "optimal" and result.polished, result.raw_status
    assert np.abs(result.x - 1.0).max() <= 1e-14
    assert result.z_box == pytest.approx([1.0, 1.0], abs=1e-12) and result.z == pytest.approx([0.0], abs=1e-12)


@pytest.mark.parametrize("backend", BACKEND_NAMES)
def test_an_infeasible_qp_is_a_status_not_an_exception(backend):
    result = solve_level_qp(_qp(5.0), backend, QP_TIME_LIMIT)
    assert result.status == "infeasible", result.raw_status
    assert result.x is None


def test_daqp_s_exit_flags_are_statuses():
    """DAQP called directly: its exit flag -1 is infeasible (through qpsolvers it was only
    "not found"), its time limit a timeout."""
    assert solve_level_qp(_qp(5.0), "daqp", QP_TIME_LIMIT).raw_status.startswith(f"exitflag {DAQP_INFEASIBLE}")
    p = make_set("random", 1, 5, n_min=60, n_max=60)[0]
    assert solve(p, "qp-cascade", backend="daqp", time_limit=1e-9).extras["levels"][0]["status"] == "timeout"


def test_the_accuracy_options_are_real_option_names():
    """piqp, clarabel and proxqp take settings by setattr: a misspelt name would pass silently."""
    for name, settings in (("piqp", piqp.DenseSolver().settings), ("clarabel", clarabel.DefaultSettings()),
                           ("proxqp", proxqp.dense.QP(2, 1, 2).settings)):
        for option, value in BACKENDS[name].accuracy.items():
            assert hasattr(settings, option), (name, option)
            assert value in (0.0, QP_EPS_ABS, True)
    assert all(hasattr(proxqp.dense.QP(2, 1, 2).settings, option) for option in BACKENDS["proxqp"].fixed)
    for backend in BACKENDS.values():
        assert set(backend.accuracy.values()) <= {0.0, QP_EPS_ABS, True}, backend.name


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


def _level_qps(count: int) -> list[LevelQP]:
    """The level QPs of the cascade and the least squares on seeded random and LWR problems."""
    asked = []

    def record(qp, backend, time_limit, initvals=None, kept=None):
        asked.append(qp)
        return solve_level_qp(qp, backend, time_limit, initvals, kept)

    original, one_qp_per_level.solve_level_qp = one_qp_per_level.solve_level_qp, record
    try:
        for problem in [*make_set("random", count, 7), *make_set("lwr", count, 7)]:
            for method in ("qp-cascade", "qp-lexls"):
                solve(problem, method, backend="clarabel")
    finally:
        one_qp_per_level.solve_level_qp = original
    return asked


@pytest.fixture(scope="module")
def level_qps():
    """Those a backend is asked (not the ones the presolve proved infeasible)."""
    return [qp for qp in _level_qps(40) if not qp.infeasible]


def test_quadprog_called_directly_gives_what_qpsolvers_gives(level_qps):
    """The same matrices as qpsolvers' conversion: the same answer, to the last bit where
    every bound is finite (the direct call leaves infinite bounds out)."""
    compared = 0
    for qp in level_qps:
        mine = solve_level_qp(qp, "quadprog", QP_TIME_LIMIT)
        theirs = qpsolvers.solve_problem(qp.to_qpsolvers(), solver="quadprog")
        assert (mine.status == "optimal") == theirs.found
        if theirs.found:
            exact = np.isfinite(qp.lb).all() and np.isfinite(qp.ub).all()
            for mine_, theirs_ in ((mine.x, theirs.x), (mine.y, theirs.y), (mine.z, qp.split_rows(theirs.z))):
                if exact:
                    np.testing.assert_array_equal(mine_, theirs_)
                elif mine_ is not None:
                    np.testing.assert_allclose(mine_, theirs_, rtol=1e-9, atol=1e-12)
            compared += exact
    assert compared > 100


def test_clarabel_called_directly_gives_what_qpsolvers_gives(level_qps):
    """The same matrices, cones and settings as qpsolvers' conversion of the dense QP (its
    bounds as rows): the same status, command and multipliers, to the last bit, before
    solve_level_qp's polish (polish.py)."""
    backend, compared = BACKENDS["clarabel"], 0
    for qp in level_qps:
        mine = backend.direct(backend, qp, QP_TIME_LIMIT, None)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # qpsolvers' word that it converts the dense matrices
            theirs = qpsolvers.solve_problem(qp.to_qpsolvers(), solver="clarabel", **backend.options(QP_TIME_LIMIT))
        assert (mine.status == "optimal") == theirs.found
        if theirs.found:
            for mine_, theirs_ in ((mine.x, theirs.x), (mine.y, theirs.y), (mine.z, qp.split_rows(theirs.z)),
                                   (mine.z_box, theirs.z_box)):
                np.testing.assert_array_equal(mine_, theirs_)
            compared += 1
    assert compared > 300


def test_osqp_kept_is_updated_where_the_sparsity_stays_and_answers_as_a_new_one(level_qps):
    """A Kept OSQP object: filled by a first solve, updated (the same object) by a QP of the
    same sizes and sparsity, whose optimal cost is a new object's to OSQP's accuracy (a level
    QP's optimum need not be one point), built anew for another sparsity; it pickles empty."""
    shape = lambda qp: (len(qp.q), qp.rows, qp.equalities, qp.one_sided_rows)  # noqa: E731
    by_shape: dict = {}
    for qp in level_qps:
        by_shape.setdefault(shape(qp), []).append(qp)
    updated = rebuilt = timed_out = 0
    for qps in by_shape.values():
        kept = Kept()
        for qp in qps:
            before = kept.solver
            mine = solve_level_qp(qp, "osqp", QP_TIME_LIMIT, None, kept)
            fresh = solve_level_qp(qp, "osqp", QP_TIME_LIMIT)
            assert kept.solver is not None
            if "timeout" in (mine.status, fresh.status):  # OSQP's time limit met in one call only
                timed_out += 1
                continue
            assert mine.status == fresh.status
            if mine.status == "optimal":
                cost = [0.5 * x.dot(qp.P).dot(x) + qp.q.dot(x) for x in (mine.x, fresh.x)]
                assert abs(cost[0] - cost[1]) <= 1e-6 * (1 + abs(cost[1]))
            updated += kept.solver is before
            rebuilt += before is not None and kept.solver is not before
    assert updated > 200 and rebuilt > 0  # 265 and 5 on these QPs
    assert timed_out <= 0.02 * len(level_qps)
    empty = pickle.loads(pickle.dumps(kept))
    assert empty.shape is None and empty.solver is None


def test_a_kept_object_goes_only_to_a_level_warm_started_and_once():
    """``kept_object``: the object an answer kept for a level goes to that level when it is
    warm-started, and is taken from the answer either way; a level started cold gets an
    empty Kept (a kept OSQP object starts from its last iterate); a cold call gets none."""
    held = Kept((1,), object())
    levels = [{"status": "optimal", "kept": held}, {"status": "infeasible", "kept": Kept()}]
    previous = Solution(qdd=np.zeros(2), scales=np.zeros(2), status="scaled", method="qp-cascade", solve_time=0.0,
                        extras={"levels": levels})
    assert kept_object(previous, 0, warm=True) is held
    assert kept_object(previous, 0, warm=True).solver is None  # taken: the next asks get a new one
    cold = kept_object(previous, 1, warm=False)
    assert cold.solver is None and "kept" not in previous.extras["levels"][1]
    assert kept_object(None, 0, warm=True) is None


def test_proxqp_called_directly_gives_what_qpsolvers_gives(level_qps):
    """The same QP and settings as qpsolvers' ``dense.solve``: the same status and command
    (proxqp is not deterministic to the last bit from one call to the next), before
    solve_level_qp's polish (polish.py). Its one-call
    ``dense.solve`` takes no infeasibility tolerances: those stay at their defaults there."""
    options = {k: v for k, v in BACKENDS["proxqp"].accuracy.items() if k not in ("eps_primal_inf", "eps_dual_inf")}
    options["max_iter"] = BACKENDS["proxqp"].fixed["max_iter"]
    compared = 0
    for qp in level_qps:
        mine = BACKENDS["proxqp"].direct(BACKENDS["proxqp"], qp, QP_TIME_LIMIT, None)  # before the polish
        theirs = qpsolvers.solve_problem(qp.to_qpsolvers(), solver="proxqp", **options)
        if theirs.found and mine.status == "optimal":
            np.testing.assert_allclose(mine.x, theirs.x, atol=1e-6)
            compared += 1
    assert compared > 100


def test_proxqp_stops_at_its_iteration_caps(monkeypatch):
    p = make_set("lwr", 1, 3)[0]
    unit = UnitProblem(p)
    level = unit.level(p.tasks[0], least_squares=False)
    qp = level_qp(level, Frozen(unit), level.g, 1.0, -level.xdd[:, None], np.eye(1), np.zeros(1),
                  np.zeros(1), np.ones(1))
    assert solve_level_qp(qp, "proxqp", QP_TIME_LIMIT).status == "optimal"
    monkeypatch.setitem(BACKENDS, "proxqp", replace(BACKENDS["proxqp"], fixed={"max_iter": 1, "max_iter_in": 1}))
    capped = solve_level_qp(qp, "proxqp", QP_TIME_LIMIT)
    assert (capped.status, capped.raw_status) == ("failed", "PROXQP_MAX_ITER_REACHED")


def test_the_backends_are_imported_at_first_use():
    import subprocess
    import sys

    code = ("import sys, sns_vs_qp; from sns_vs_qp.methods.qp import cascade, lexls, daqp_hier; "
            "print(sorted(m for m in ('qpsolvers', 'quadprog', 'daqp', 'osqp', 'proxsuite', 'clarabel', 'piqp', "
            "'scipy.sparse') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


@pytest.mark.parametrize("backend", ["osqp", "clarabel"])
def test_a_backend_time_limit_is_a_timeout_status(backend):
    p = make_problem([([1.0, 0.0], 0.5), ([0.0, 1.0], 0.5)], -np.ones(2), np.ones(2))
    sol = solve(p, "qp-cascade", backend=backend, time_limit=1e-9)
    assert sol.status == "timeout"
    assert [level["status"] for level in sol.extras["levels"]] == ["timeout", "timeout"]
    assert np.array_equal(sol.scales, [0.0, 0.0])
