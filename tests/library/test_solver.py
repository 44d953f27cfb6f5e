"""The Solver of a loop gives the answers of ``solve`` on the same arrays (docs/library.md, *Use in a 1 kHz loop*)."""

import re

import numpy as np
import pytest

from sns_vs_qp import MethodError, Problem, ProblemError, Solution, Solver, Task, honesty, method_info, solve
from sns_vs_qp.problem_sets import make_set
from sns_vs_qp.tolerances import EXACT_RTOL

#: The SNS family and the task-priority baselines: one compiled kernel or plain numpy, deterministic.
SNS_FAMILY = [("sns", {}), ("sns-optimal", {}), ("sns-fast", {}), ("sns-fast", {"optimal": True}),
              ("tp-scaled", {}), ("tp-clip", {})]
#: The QP methods, on a direct backend and an iterative one where they take a backend.
QP_FAMILY = [("qp-cascade", {"backend": "quadprog"}), ("qp-cascade", {"backend": "proxqp"}), ("daqp-hier", {}),
             ("qp-lexls", {"backend": "daqp"}), ("qp-weighted", {"backend": "quadprog"})]


def _arrays(problem: Problem) -> tuple:
    """The problem as a loop hands it over: fresh arrays, None for J = I."""
    return ([None if t.is_configuration_space else t.J.copy() for t in problem.tasks],
            [t.xdd.copy() for t in problem.tasks], problem.lower.copy(), problem.upper.copy(),
            [t.drift.copy() for t in problem.tasks])


def _solver_for(solvers: dict, problem: Problem, method: str, options: dict) -> Solver:
    """The Solver of ``problem``'s shape in ``solvers``, made on first use."""
    shape = (problem.n, problem.sizes, tuple(t.is_configuration_space for t in problem.tasks))
    if shape not in solvers:
        solvers[shape] = Solver.for_stack(method, problem.tasks, **options)
    return solvers[shape]


@pytest.fixture(scope="module")
def mixed_1000():
    """1,000 seeded problems of every shape of the default sets: random, lwr and hard."""
    return [*make_set("random", 334, 5), *make_set("lwr", 333, 5), *make_set("hard", 333, 5)]


@pytest.fixture(scope="module")
def loop_300():
    """300 samples of one shape (LWR, levels [3, 1]), as a loop solves them."""
    return list(make_set("lwr", 300, 6, share_damping=0.0))


@pytest.mark.slow
@pytest.mark.parametrize(("method", "options"), SNS_FAMILY, ids=lambda v: str(v))
def test_sns_family_solver_equals_solve(method, options, mixed_1000, loop_300):
    """On 1,000 problems of every shape (one Solver per shape) and a loop of 300 samples (one
    Solver), every answer equals ``solve``'s to 1e-12 (sns-fast's bit for bit)."""
    for problems in (mixed_1000, loop_300):
        solvers: dict = {}
        for problem in problems:
            got = _solver_for(solvers, problem, method, options).solve(*_arrays(problem))
            want = solve(problem, method, **options)
            assert got.status == want.status, problem.name
            np.testing.assert_allclose(got.scales, want.scales, rtol=0, atol=EXACT_RTOL, err_msg=problem.name)
            np.testing.assert_allclose(got.qdd, want.qdd, rtol=0, atol=EXACT_RTOL * (1 + np.abs(want.qdd).max()),
                                       err_msg=problem.name)
            if method == "sns-fast":
                assert np.array_equal(got.qdd, want.qdd) and np.array_equal(got.scales, want.scales)
        if problems is loop_300:
            assert len(solvers) == 1


def _is_warm_solve(problem: Problem, got: Solution, last: Solution | None, method: str, options: dict) -> bool:
    """Assert that the Solver's answer ``got`` is honest at the method's accuracy and is ``solve``'s
    warm-started from ``last`` (cold when ``got`` was made again cold), to that accuracy
    (proxqp's last digits vary from call to call); False, with nothing compared, when a
    backend's time limit was met in one of the two calls only (one has a command, one not)."""
    info = method_info(method)
    want = solve(problem, method, **({} if got.extras.get("cold_retry") else {"warm_start": last}), **options)
    verdicts = honesty.check(problem, got, info.aim, info.keeps_box, info.accuracy)
    assert all(v.honest for v in verdicts), (problem.name, verdicts)
    if got.has_command != want.has_command:
        return False
    assert got.status == want.status, problem.name
    if got.has_command:
        np.testing.assert_allclose(got.scales, want.scales, rtol=0, atol=info.accuracy, err_msg=problem.name)
        np.testing.assert_allclose(got.qdd, want.qdd, rtol=0, atol=info.accuracy * (1 + np.abs(want.qdd).max()),
                                   err_msg=problem.name)
    return True


@pytest.mark.slow
@pytest.mark.parametrize(("method", "options"), QP_FAMILY, ids=lambda v: str(v))
def test_qp_solver_is_solve_warm_started_and_honest(method, options, mixed_1000, loop_300):
    """The Solver of a QP method is ``solve`` warm-started from its last answer (the same
    answer to the method's accuracy, or the cold one when the warm call had no command; a call
    that meets a backend's time limit, in one of the two only, at most once in a hundred), and
    every warm-started answer meets the honesty check at that accuracy."""
    calls = warm = unmatched = 0
    for problems in (mixed_1000, loop_300):
        solvers: dict = {}
        for problem in problems:
            solver = _solver_for(solvers, problem, method, options)
            last = solver._last
            got = solver.solve(*_arrays(problem))
            calls, warm = calls + 1, warm + (last is not None)
            unmatched += not _is_warm_solve(problem, got, last, method, options)
        calls -= len(solvers)  # the first call of each shape starts cold
    assert warm >= 0.97 * calls  # every later call is warm, but after a call without a command
    assert unmatched <= 0.01 * calls


@pytest.mark.slow
def test_an_osqp_cascade_keeps_its_osqp_objects_from_sample_to_sample(loop_300):
    """Through a Solver, each warm-started level of the OSQP cascade solves in the ``OSQP``
    object the last answer kept for it (``extras["levels"][k]["kept"]``, updated where the
    sizes and the sparsity stay); the answers are those of
    :func:`test_qp_solver_is_solve_warm_started_and_honest` (``_is_warm_solve``; the Solver
    takes the kept objects from ``last`` before ``solve`` is called warm from it)."""
    solver = Solver.for_stack("qp-cascade", loop_300[0].tasks, backend="osqp")
    same_object = levels = unmatched = 0
    before: list = []
    for problem in loop_300:
        last = solver._last
        got = solver.solve(*_arrays(problem))
        solvers = [level.get("kept") and level["kept"].solver for level in got.extras["levels"]]
        same_object += sum(a is not None and a is b for a, b in zip(solvers, before))
        levels, before = levels + len(solvers), solvers
        unmatched += not _is_warm_solve(problem, got, last, "qp-cascade", {"backend": "osqp"})
    # 2 levels x 300 samples, measured 332 of 600: these samples are independent states, and the
    # second level's QP changes size with the joints the first pins
    assert same_object >= 0.5 * levels and unmatched <= 0.01 * len(loop_300)


def test_a_warm_call_without_a_command_is_made_again_cold_where_a_level_was_warm_started(monkeypatch, loop_300):
    """A warm call without a command is made again cold when a level that gave none was
    warm-started or does not say, not when each of them was started cold already (a cold
    call would solve the same level from the same start)."""
    problem = loop_300[0]
    calls = []

    def answer(levels):
        def run(info, problem, options):
            calls.append(options.get("warm_start") is not None)
            if options.get("warm_start") is None:
                return solve(problem, "qp-cascade", backend="proxqp")
            return Solution(qdd=np.zeros(problem.n), scales=np.zeros(problem.levels), status="failed",
                            method="qp-cascade[proxqp]", solve_time=1.0, extras={"levels": levels})
        return run

    cases = [([{"status": "optimal", "warm_start": True}, {"status": "failed", "warm_start": False}], False),
             ([{"status": "optimal", "warm_start": False}, {"status": "failed", "warm_start": True}], True),
             ([{"status": "optimal"}, {"status": "timeout"}], True), (None, True)]
    for levels, again in cases:
        solver = Solver.for_stack("qp-cascade", problem.tasks, backend="proxqp")
        solver.solve(*_arrays(problem))
        monkeypatch.setattr("sns_vs_qp.methods.solver.run_method", answer(levels))
        calls.clear()
        got = solver.solve(*_arrays(problem))
        monkeypatch.undo()
        assert calls == ([True, False] if again else [True])
        assert got.has_command == again and bool(got.extras.get("cold_retry")) == again


def test_solver_takes_rows_and_the_inner_box():
    """A box-only method solves the inner box of a sample with rows, a QP method the rows."""
    for problem in make_set("lwr-torque", 5, 0):
        J, xdd, lower, upper, drift = _arrays(problem)
        rows = {"G": problem.G, "h": problem.h, "inner_lower": problem.inner_lower,
                "inner_upper": problem.inner_upper}
        for method in ("sns-fast", "daqp-hier"):
            got = Solver.for_stack(method, problem.tasks).solve(J, xdd, lower, upper, drift, **rows)
            want = solve(problem, method)
            assert np.array_equal(got.qdd, want.qdd) and got.extras.get("box") == want.extras.get("box")
        assert got.extras.get("box") is None and want.extras.get("box") is None  # daqp-hier takes the rows


@pytest.mark.parametrize("method", ["sns-fast", "daqp-hier"])
def test_out_receives_the_command_and_the_warm_start_keeps_its_own(method, loop_300):
    """``out=`` gets the command; the answer kept to start the next sample from is not the
    caller's array, and a bad ``out`` is refused before the solver changes."""
    problem, other = loop_300[0], loop_300[1]
    solver = Solver(method, problem.n, problem.sizes)
    out = np.full(problem.n, np.nan)
    got = solver.solve(*_arrays(problem), out=out)
    assert got.qdd is out and np.array_equal(out, solve(problem, method).qdd)
    kept = solver._last
    out[...] = 1e6
    assert kept is None or np.array_equal(kept.qdd, solve(problem, method).qdd)
    with pytest.raises(ProblemError, match=r"^out: expected a float64 array of shape \(7,\)"):
        solver.solve(*_arrays(other), out=np.zeros(3))
    assert solver._last is kept


def test_configuration_space_level_given_as_none():
    """A configuration-space level (eq. 11) named at construction takes J = None or I."""
    rng = np.random.default_rng(3)
    J1, lower, upper = rng.normal(size=(2, 4)), -np.ones(4), np.ones(4)
    xdd = [rng.normal(size=2), rng.normal(size=4)]
    want = solve(Problem((Task(J1, xdd[0]), Task(np.eye(4), xdd[1])), lower, upper), "sns-fast")
    solver = Solver("sns-fast", 4, (2, 4), configuration_space=(1,))
    for J2 in (None, np.eye(4)):
        assert np.array_equal(solver.solve([J1, J2], xdd, lower, upper).qdd, want.qdd)
    with pytest.raises(ProblemError, match=r"J\[1\]: level 1 is a configuration-space task"):
        solver.solve([J1, 2 * np.eye(4)], xdd, lower, upper)
    with pytest.raises(ProblemError, match=r"J\[1\] is the identity.*configuration_space"):
        Solver("sns-fast", 4, (2, 4)).solve([J1, np.eye(4)], xdd, lower, upper)


#: A bad argument of a call, the start of its message (literal) and how it spoils a good call.
BAD_CALLS = [
    ("J[0]: shape (2, 7), expected (3, 7)", lambda a: {**a, "J": [a["J"][0][:2], a["J"][1]]}),
    ("xdd[1]: shape (2,), expected (1,)", lambda a: {**a, "xdd": [a["xdd"][0], np.zeros(2)]}),
    ("drift[0]: shape (7,), expected (3,)", lambda a: {**a, "drift": [np.zeros(7), a["drift"][1]]}),
    ("lower: shape (6,), expected (7,)", lambda a: {**a, "lower": a["lower"][:6]}),
    ("J: expected a list or tuple of 2 entries", lambda a: {**a, "J": a["J"][:1]}),
    ("xdd: expected a list or tuple of 2 entries", lambda a: {**a, "xdd": np.zeros(4)}),
    ("J[1][0, 3]: value nan is not finite", lambda a: {**a, "J": [a["J"][0], _with(a["J"][1], (0, 3), np.nan)]}),
    ("xdd[0][2]: value inf is not finite", lambda a: {**a, "xdd": [_with(a["xdd"][0], 2, np.inf), a["xdd"][1]]}),
    ("upper[4]: value 10000000000000.0 exceeds the limit", lambda a: {**a, "upper": _with(a["upper"], 4, 1e13)}),
    ("lower[2] = ", lambda a: {**a, "lower": _with(a["lower"], 2, a["upper"][2] + 1)}),
    ("xdd[1]: an array of strings", lambda a: {**a, "xdd": [a["xdd"][0], np.array(["a"])]}),
]


def _with(array: np.ndarray, index, value: float) -> np.ndarray:
    array = array.copy()
    array[index] = value
    return array


@pytest.mark.parametrize("method", ["sns-fast", "sns", "daqp-hier"])
@pytest.mark.parametrize(("message", "spoil"), BAD_CALLS, ids=[m for m, _ in BAD_CALLS])
def test_a_bad_call_names_the_argument_and_the_solver_goes_on(method, message, spoil, loop_300):
    problem, other = loop_300[1], loop_300[2]
    J, xdd, lower, upper, drift = _arrays(problem)
    good = {"J": J, "xdd": xdd, "lower": lower, "upper": upper, "drift": drift}
    solver = Solver(method, problem.n, problem.sizes, **({"warm_start": None} if method == "daqp-hier" else {}))
    with pytest.raises(ProblemError, match="^" + re.escape(message)):
        solver.solve(**spoil(good))
    got = solver.solve(*_arrays(other))
    assert np.array_equal(got.qdd, solve(other, method).qdd)


def test_construction_is_checked():
    with pytest.raises(MethodError, match="unknown method"):
        Solver("no-such-method", 7, (3,))
    with pytest.raises(MethodError, match="has no option 'gain'"):
        Solver("sns-fast", 7, (3,), gain=2.0)
    with pytest.raises(ProblemError, match=r"sizes\[1\] = 8: a level has 1 to n = 7 rows"):
        Solver("sns-fast", 7, (3, 8))
    with pytest.raises(ProblemError, match="n must be a positive integer"):
        Solver("sns-fast", 0, (1,))
    with pytest.raises(ProblemError, match="configuration_space: 0 is not a level of n = 7 rows"):
        Solver("sns-fast", 7, (3,), configuration_space=(0,))
    for named in ((1, 1), (True,), (-1,), (2,)):
        with pytest.raises(ProblemError, match="configuration_space: .* is not a level of n = 7 rows named once"):
            Solver("sns-fast", 7, (3, 7), configuration_space=named)
    with pytest.raises(ProblemError, match="configuration_space must be a sequence of level indices"):
        Solver("sns-fast", 7, (3, 7), configuration_space=1)
