"""qp-lexls and daqp-hier: the same hierarchical least squares, by a QP backend
level by level and by DAQP's own hierarchy in one call."""

import pickle
from dataclasses import replace

import numpy as np
import pytest
from helpers import make_problem

from sns_vs_qp import Problem, Task, honesty, method_info, solve
from sns_vs_qp.methods.qp.daqp_hier import equal_row_norms
from sns_vs_qp.metrics import bound_violation, task_errors
from sns_vs_qp.problem_sets.random import random_set

pytestmark = pytest.mark.filterwarnings("error")

COUNT, SEED = 300, 2028
ERROR_TOL = 1e-5  # the tolerance on task errors
#: The backends compared with DAQP's hierarchy problem by problem. proxqp, osqp, piqp and
#: daqp itself call some lower levels infeasible where nothing is left to choose (a few
#: problems in a hundred on this set) and keep the command above, which DAQP does too.
EXACT_BACKENDS = ("clarabel", "quadprog")


def _unit_rows(problem: Problem) -> Problem:
    """The same problem with every task row scaled to norm 1 (rows of ``J``, ``xdd``, drift)."""
    tasks = []
    for t in problem.tasks:
        r = np.linalg.norm(t.J, axis=1)
        tasks.append(Task(J=t.J / r[:, None], xdd=t.xdd / r, drift=t.drift / r, name=t.name))
    return Problem(tasks=tuple(tasks), lower=problem.lower, upper=problem.upper, name=problem.name, meta=problem.meta)


@pytest.fixture(scope="module")
def problem_sets():
    raw = list(random_set(count=COUNT, seed=SEED))
    return {"unit rows": [_unit_rows(p) for p in raw], "raw rows": raw}


@pytest.fixture(scope="module")
def daqp_answers(problem_sets):
    return {kind: [solve(p, "daqp-hier") for p in problems] for kind, problems in problem_sets.items()}


@pytest.mark.parametrize("kind", ["unit rows", "raw rows"])
@pytest.mark.parametrize("backend", EXACT_BACKENDS)
def test_lexls_and_daqp_hier_give_the_same_task_errors(problem_sets, daqp_answers, kind, backend):
    """On unit rows DAQP's row weighting is the identity; on raw rows the equal-norm
    rotation (daqp_hier.equal_row_norms) makes it so."""
    differ = []
    for p, d in zip(problem_sets[kind], daqp_answers[kind]):
        assert d.status in ("optimal", "scaled"), (p.name, d.extras["levels"][0]["raw_status"])
        sol = solve(p, "qp-lexls", backend=backend)
        gap = np.abs(task_errors(p, sol.qdd) - task_errors(p, d.qdd))
        if np.max(gap) > ERROR_TOL:
            differ.append((p.name, p.sizes, gap))
        assert bound_violation(p, d.qdd) <= 1e-6 and bound_violation(p, sol.qdd) <= 1e-6
    for name, sizes, gap in differ:
        print(f"  {name} m={sizes}: |task error difference| per level {gap}")
    assert not differ


def test_daqp_hier_weights_rows_as_qp_lexls_does():
    # one level that cannot be met, rows of norms 2 and 1: 2 q1 = 4 and q1 = 0.
    # Least squares: q1 = 8/5; DAQP's own row normalisation alone would give q1 = 1.
    p = Problem(tasks=(Task(J=[[2.0, 0.0, 0.0], [1.0, 0.0, 0.0]], xdd=[4.0, 0.0]),),
                lower=-10 * np.ones(3), upper=10 * np.ones(3))
    for method in ("daqp-hier", "qp-lexls"):
        assert solve(p, method).qdd == pytest.approx([1.6, 0.0, 0.0], abs=1e-7), method


def test_equal_row_norms_is_an_orthogonal_change_of_rows():
    rng = np.random.default_rng(3)
    for m in (1, 2, 3, 6):
        J = rng.standard_normal((m, 7)) * rng.uniform(0.1, 10.0, (m, 1))
        b = rng.standard_normal(m)
        J2, b2 = equal_row_norms(J, b)
        norms = np.linalg.norm(J2, axis=1)
        assert np.allclose(norms, norms[0], rtol=1e-12)
        assert np.allclose(J2.T @ J2, J.T @ J) and np.allclose(J2.T @ b2, J.T @ b)
        assert b2 @ b2 == pytest.approx(b @ b)
    J = np.array([[1.0, 0.0], [0.0, 1.0]])
    assert np.array_equal(equal_row_norms(J, np.ones(2))[0], J)


@pytest.mark.parametrize("method", ["qp-lexls", "daqp-hier"])
def test_paper_4r_is_executed_exactly(paper_4r, method):
    p = paper_4r
    sol = solve(p, method)
    assert sol.status == "optimal" and np.allclose(sol.scales, 1.0, atol=1e-6)
    assert np.all(task_errors(p, sol.qdd) < 1e-6) and bound_violation(p, sol.qdd) <= 1e-9
    assert sol.solve_time > 0.0 and sol.extras["build_time"] > 0.0


def test_a_level_beyond_the_box_is_met_in_least_squares_at_its_fitted_scale():
    # level 1 asks q1 = 3 inside |q| <= 1: least squares q1 = 1, the fitted scale
    # (hierarchy.fitted_scale) 1/3; level 2 asks q2 = 0, which q2 = 0 meets: scale 1
    p = make_problem([([[1.0, 0.0]], 3.0), ([[0.0, 1.0]], 0.0)], -np.ones(2), np.ones(2))
    for method in ("qp-lexls", "daqp-hier"):
        sol = solve(p, method)
        assert sol.qdd == pytest.approx([1.0, 0.0], abs=1e-7), method
        assert sol.scales == pytest.approx([1.0 / 3.0, 1.0], abs=1e-7), method


def test_a_warm_start_gives_the_same_answer_and_the_method_names_its_backend(paper_4r):
    p = paper_4r
    cold = solve(p, "daqp-hier")
    warm = solve(p, "daqp-hier", warm_start=cold)
    assert warm.extras["warm_start"] and np.allclose(warm.qdd, cold.qdd, atol=1e-7)
    assert cold.method == "daqp-hier" and solve(p, "qp-lexls", backend="piqp").method == "qp-lexls[piqp]"


def _turning_loop(problem: Problem, count: int = 300) -> list[Problem]:
    """``count`` samples of a loop around ``problem``: its task accelerations grow, shrink and
    turn a little from sample to sample (one period over the loop), the box and the Jacobians kept."""
    samples = []
    for k in range(count):
        a = 2.0 * np.pi * k / count
        tasks = tuple(Task(t.J, t.xdd * (1.0 + 0.5 * np.sin(a)) + 0.3 * np.abs(t.xdd).max() * np.cos(a), t.drift)
                      for t in problem.tasks)
        samples.append(Problem(tasks, problem.lower, problem.upper))
    return samples


def _iterations(solution) -> int:
    """DAQP's iterations, from the level's raw status ``exitflag e, N iterations``."""
    return int(solution.extras["levels"][0]["raw_status"].split(", ")[1].split()[0])


def test_a_warm_start_hands_daqps_workspace_on_and_answers_as_from_the_command(lwr_one_shape):
    """On loops of 300 samples around six LWR problems, each call warm-started from the last
    answer takes over the DAQP workspace that answer kept (its working set) and answers as
    DAQP started from the last command's bounds (``primal_start``, a new workspace) does, to
    the method's accuracy, honestly; on the loop where the box binds, in fewer than half the
    iterations of a cold start. A second call from the same answer finds the workspace gone
    and starts from the command; a pickled answer keeps an empty workspace."""
    info = method_info("daqp-hier")
    iterations = {"warm": 0, "cold": 0}
    for problem in lwr_one_shape[:6]:
        samples = _turning_loop(problem)
        last = solve(samples[0], "daqp-hier", warm_start=solve(samples[0], "daqp-hier"))
        for sample in samples[1:]:
            kept = last.extras["workspace"]
            from_command = solve(sample, "daqp-hier", warm_start=replace(
                last, extras={key: value for key, value in last.extras.items() if key != "workspace"}))
            got = solve(sample, "daqp-hier", warm_start=last)
            assert "workspace" not in last.extras and got.extras["workspace"] is kept
            assert got.status == from_command.status
            np.testing.assert_allclose(got.scales, from_command.scales, rtol=0, atol=info.accuracy)
            np.testing.assert_allclose(got.qdd, from_command.qdd, rtol=0,
                                       atol=info.accuracy * (1 + np.abs(from_command.qdd).max()))
            assert all(v.honest for v in honesty.check(sample, got, info.aim, info.keeps_box, info.accuracy))
            if problem is lwr_one_shape[2]:
                iterations["warm"] += _iterations(got)
                iterations["cold"] += _iterations(solve(sample, "daqp-hier"))
            used, last = last, got
        assert np.array_equal(solve(samples[-1], "daqp-hier", warm_start=used).qdd, from_command.qdd)
    assert iterations["warm"] < 0.5 * iterations["cold"]
    restored = pickle.loads(pickle.dumps(last))
    assert restored.extras["workspace"].layout is None
    np.testing.assert_allclose(solve(samples[-1], "daqp-hier", warm_start=restored).qdd, last.qdd, rtol=0,
                               atol=info.accuracy * (1 + np.abs(last.qdd).max()))
