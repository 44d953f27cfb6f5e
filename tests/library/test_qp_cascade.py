"""qp-cascade: the paper's example on every backend, agreement of every backend
with the exact reference on 1,000 seeded random problems, and SNS never above it.

The problems, their references and sns's answers are the fixtures ``random_1000``,
``exact_references`` and ``sns_answers`` (tests/library/conftest.py), which
tests/library/test_sns_optimal.py shares."""

from collections import Counter
from dataclasses import replace

import numpy as np
import pytest
from helpers import make_problem

from sns_vs_qp import MethodError, solve
from sns_vs_qp.closed_loop.simulation import SETTINGS, run_scenario, sample_problems
from sns_vs_qp.methods.qp.backends import BACKENDS
from sns_vs_qp.methods.qp.cascade import comparable_levels
from sns_vs_qp.methods.qp.unit_size import UnitProblem
from sns_vs_qp.metrics import bound_violation, lexicographic_gap, task_errors
from sns_vs_qp.problem import Problem
from sns_vs_qp.tolerances import AGREE_TOL, CERTIFIED_FEASIBILITY, CERTIFIED_SCALE_GAP, QP_ACCURACY, QP_ROW_FLOOR

pytestmark = pytest.mark.filterwarnings("error")

SCALE_TOL = 1e-4  # the agreement tolerance on scales
BOX_TOL = 1e-6
MIN_AGREEMENT = {name: 0.90 if name == "osqp" else 0.97 for name in BACKENDS}


@pytest.mark.parametrize("exact", [False, True])
@pytest.mark.parametrize("backend", list(BACKENDS))
def test_paper_4r_is_executed_exactly_on_every_backend(paper_4r, backend, exact):
    sol = solve(paper_4r, "qp-cascade", backend=backend, exact=exact)
    assert sol.status == "optimal"
    assert sol.method == f"qp-cascade[{backend}{',exact' if exact else ''}]"
    assert np.allclose(sol.scales, [1.0, 1.0], atol=AGREE_TOL)
    assert np.all(task_errors(paper_4r, sol.qdd) < 1e-6)
    assert bound_violation(paper_4r, sol.qdd) <= 1e-9
    assert sol.solve_time == pytest.approx(sum(level["solve_time"] for level in sol.extras["levels"]))
    assert sol.extras["build_time"] > 0.0


@pytest.mark.slow
def test_the_reference_certifies_every_level(random_1000, exact_references):
    statuses = [level["status"] for ref in exact_references for level in ref.extras["levels"]]
    assert set(statuses) <= {"optimal", "infeasible"}
    assert all(level["certified"] for ref in exact_references for level in ref.extras["levels"])
    for ref in exact_references:
        for level in ref.extras["levels"]:
            if level["status"] == "optimal":
                lo, hi = level["scale_interval"]
                assert 0.0 <= hi - lo <= CERTIFIED_SCALE_GAP
    for p, ref in zip(random_1000, exact_references):  # certified to CERTIFIED_FEASIBILITY relative to the bounds
        assert bound_violation(p, ref.qdd) <= CERTIFIED_FEASIBILITY * max(1.0, np.max(np.abs(p.upper)))


@pytest.mark.slow
@pytest.mark.parametrize("backend", list(BACKENDS))
def test_every_backend_agrees_with_the_exact_reference(random_1000, exact_references, backend):
    differ, worst_box = [], 0.0
    for p, ref in zip(random_1000, exact_references):
        sol = solve(p, "qp-cascade", backend=backend)
        worst_box = max(worst_box, bound_violation(p, sol.qdd))
        gap = float(np.max(np.abs(sol.scales - ref.scales)))
        if gap > SCALE_TOL:
            raw = [level["raw_status"] for level in sol.extras["levels"]]
            differ.append((p.name, p.sizes, gap, np.round(ref.scales, 6), np.round(sol.scales, 6), raw))
    print(f"\nqp-cascade[{backend}]: {len(differ)} of {len(random_1000)} problems differ from the reference "
          f"by > {SCALE_TOL}")
    for name, sizes, gap, ref_scales, scales, raw in differ:
        print(f"  {name} m={sizes}: max |ds| = {gap:.3g}, reference {ref_scales}, got {scales} {raw}")
    assert 1.0 - len(differ) / len(random_1000) >= MIN_AGREEMENT[backend]
    assert worst_box <= BOX_TOL


@pytest.mark.slow
def test_sns_is_never_lexicographically_better_than_the_reference(random_1000, exact_references, sns_answers):
    above = []
    for p, ref, sol in zip(random_1000, exact_references, sns_answers, strict=True):
        k = comparable_levels(p, ref)
        gap, level = lexicographic_gap(sol.scales[:k], ref.scales[:k])
        if gap > 0.0:
            above.append((p.name, level, gap, sol.scales, ref.scales))
    for name, level, gap, scales, ref_scales in above:
        print(f"  {name}: sns above the reference by {gap:.3g} at level {level}: {scales} vs {ref_scales}")
    assert not above


def test_a_level_that_cannot_be_executed_is_scale_0_and_keeps_its_value():
    # level 1: q1 + 5 = s with |q1| <= 1 has no s in [0, 1]: not executed, q1 stays at 0,
    # and level 2, q1 + q2 = 1.5, is then executed at q2 = 1.5 s <= 1, s = 2/3
    p = make_problem([([1.0, 0.0], 1.0, [5.0]), ([1.0, 1.0], 1.5)], -np.ones(2), np.ones(2))
    for backend in BACKENDS:
        for exact in (False, True):
            sol = solve(p, "qp-cascade", backend=backend, exact=exact)
            assert sol.extras["levels"][0]["status"] == "infeasible", (backend, exact)
            assert sol.scales[0] == 0.0
            assert sol.scales[1] == pytest.approx(2.0 / 3.0, abs=AGREE_TOL)
            assert sol.qdd == pytest.approx([0.0, 1.0], abs=1e-6)
            assert sol.level_qdd[0] == pytest.approx([0.0, 0.0], abs=1e-6)


def test_fixed_joints_and_the_projection_are_reported(paper_4r):
    sol = solve(paper_4r, "qp-cascade", backend="clarabel")
    assert sol.extras["fixed_joints"] == 0 and 0.0 <= sol.extras["projection"] <= 1e-6
    lower, upper = paper_4r.lower.copy(), paper_4r.upper.copy()
    lower[0] = upper[0] = 0.25  # a box of width 0: the joint leaves the QPs, fixed in it
    pinned = Problem(paper_4r.tasks, lower, upper)
    for backend in BACKENDS:
        sol = solve(pinned, "qp-cascade", backend=backend)
        assert sol.extras["fixed_joints"] == 1 and sol.qdd[0] == 0.25
    with pytest.raises(MethodError, match="alpha"):
        solve(paper_4r, "qp-cascade", exact=True, alpha=1e-3)
    with pytest.raises(MethodError, match="alpha"):
        solve(paper_4r, "qp-cascade", alpha=0.0)


def test_a_warm_start_gives_the_same_answer(paper_4r):
    for backend in BACKENDS:
        cold = solve(paper_4r, "qp-cascade", backend=backend)
        warm = solve(paper_4r, "qp-cascade", backend=backend, warm_start=cold)
        assert warm.extras["warm_start"] == BACKENDS[backend].warm_start
        assert np.allclose(warm.scales, cold.scales, atol=1e-6) and np.allclose(warm.qdd, cold.qdd, atol=1e-5)
    other = solve(make_problem([([1.0, 0.0], 0.5)], -np.ones(2), np.ones(2)), "sns")
    with pytest.raises(MethodError, match="warm_start"):
        solve(paper_4r, "qp-cascade", warm_start=other)


def test_a_warm_start_starts_the_levels_its_answer_solved(lwr_one_shape):
    """On the 30 LWR problems, a level the warm start's answer found infeasible starts cold
    (proxqp's own start), every other level from the answer's command, and the answer is the
    cold one; from an answer without level records (sns's) every level starts warm."""
    infeasible = 0
    for p in lwr_one_shape:
        cold = solve(p, "qp-cascade", backend="proxqp")
        warm = solve(p, "qp-cascade", backend="proxqp", warm_start=cold)
        statuses = [level["status"] for level in cold.extras["levels"]]
        assert [level["warm_start"] for level in warm.extras["levels"]] == [s == "optimal" for s in statuses]
        assert warm.extras["warm_start"] and warm.status == cold.status
        np.testing.assert_allclose(warm.scales, cold.scales, rtol=0, atol=1e-6)
        np.testing.assert_allclose(warm.qdd, cold.qdd, rtol=0, atol=1e-6 * (1 + np.abs(cold.qdd).max()))
        infeasible += "infeasible" in statuses
    assert infeasible == 16
    from_sns = solve(lwr_one_shape[0], "qp-cascade", backend="proxqp", warm_start=solve(lwr_one_shape[0], "sns"))
    assert [level["warm_start"] for level in from_sns.extras["levels"]] == [True, True]


@pytest.mark.slow
def test_a_level_asked_almost_nothing_has_rows_of_bounded_size_and_is_solved():
    """S4's second level holds the elbow in its plane and asks 1e-18 to 1e-14 at first: its
    unit-size rows are divided by at least QP_ROW_FLOOR times its reach, so that no row sum
    of ``|J|`` exceeds 1 / QP_ROW_FLOOR, and on S4's first 200 samples proxqp fails none
    (some 70 with the rows divided by the level's size alone, norms up to 1e17) and the
    elbow's task error of proxqp and clarabel is quadprog's, to the method's accuracy, on 98
    and 190 (19 and 112 without the floor)."""
    problems = sample_problems(run_scenario("S4", "sns-fast", settings=replace(SETTINGS, max_time=200 * SETTINGS.T)))
    assert len(problems) == 200 and min(np.abs(p.tasks[1].xdd).max() for p in problems) < 1e-14
    statuses, same = Counter(), Counter()
    for problem in problems:
        level = UnitProblem(problem).level(problem.tasks[1], least_squares=False)
        assert np.abs(level.J).sum(axis=1).max() <= (1 + 1e-12) / QP_ROW_FLOOR
        exact = task_errors(problem, solve(problem, "qp-cascade", backend="quadprog").qdd)[1]
        for backend in ("proxqp", "clarabel"):
            sol = solve(problem, "qp-cascade", backend=backend)
            statuses[backend, str(sol.status)] += 1
            same[backend] += abs(task_errors(problem, sol.qdd)[1] - exact) <= QP_ACCURACY * (
                1 + np.abs(problem.tasks[1].xdd).max())
    assert statuses["proxqp", "failed"] == 0 and statuses["clarabel", "failed"] <= 2
    assert same["proxqp"] >= 90 and same["clarabel"] >= 180
