"""SNS invariants on 5,000 seeded random problems."""

from collections import Counter

import numpy as np
import pytest

from sns_vs_qp import Problem, solve
from sns_vs_qp.linalg import pinv_rank
from sns_vs_qp.methods.baselines import task_priority
from sns_vs_qp.metrics import bound_violation
from sns_vs_qp.problem_sets.random import random_set

#: Thousands of problems, or a whole run: the slow part of the suite.
pytestmark = pytest.mark.slow

COUNT = 5000


@pytest.fixture(scope="module")
def solved():
    problems = random_set(count=COUNT, seed=2026)
    return [(p, solve(p, "sns")) for p in problems]


def _truncated(problem: Problem, levels: int) -> Problem:
    return Problem(tasks=problem.tasks[:levels], lower=problem.lower, upper=problem.upper)


def _rel(x, scale):
    return np.linalg.norm(x) / (1.0 + scale)


def test_the_set_covers_what_it_should(solved):
    kinds = Counter(p.meta["kind"] for p, _ in solved)
    statuses = Counter(s.status for _, s in solved)
    sizes = Counter(p.n for p, _ in solved)
    assert kinds["feasible"] > 1000 and kinds["conflicting"] > 1000
    assert sum(p.meta["drift"] for p, _ in solved) > 1000
    assert sum(p.tasks[-1].is_configuration_space for p, _ in solved) > 100
    assert set(sizes) == set(range(3, 13))
    assert set(len(p.tasks) for p, _ in solved) == {1, 2, 3, 4}
    assert statuses["optimal"] > 500 and statuses["scaled"] > 1000


def test_never_leaves_the_box(solved):
    worst = max(bound_violation(p, s.qdd) / (1 + np.max(np.abs(p.upper - p.lower))) for p, s in solved)
    assert worst <= 1e-9


def test_scales_in_unit_interval_and_iterations_bounded(solved):
    for p, s in solved:
        assert np.all((s.scales >= 0.0) & (s.scales <= 1.0))
        assert s.iterations <= p.levels * (p.n + 1)


def test_executed_levels_are_exact_at_their_scale(solved):
    """J_k qdd + drift_k = s_k xdd_k (1e-9 relative) for every executed level of full rank
    in the null space above (configuration-space levels execute only their projection)."""
    checked = 0
    for p, s in solved:
        P = np.eye(p.n)
        for k, task in enumerate(p.tasks):
            JP = task.J @ P
            JP_pinv, rank = pinv_rank(JP, np.linalg.norm(task.J, 2))[:2]
            if s.scales[k] > 0 and rank == task.m and not task.is_configuration_space:
                residual = task.J @ s.qdd + task.drift - s.scales[k] * task.xdd
                size = np.linalg.norm(task.xdd) + np.linalg.norm(task.drift)
                size += np.linalg.norm(task.J) * np.linalg.norm(s.qdd)
                assert _rel(residual, size) <= 1e-9, (p.name, k)
                checked += 1
            P = P - JP_pinv @ JP
    assert checked > 5000


def test_adding_lower_levels_never_changes_higher_levels(solved):
    checked = 0
    for p, s in solved:
        for k in range(1, p.levels):
            upper_only = solve(_truncated(p, k), "sns")
            for i in range(k):
                J = p.tasks[i].J
                diff = J @ s.qdd - J @ upper_only.qdd
                assert _rel(diff, np.linalg.norm(J) * np.linalg.norm(upper_only.qdd)) <= 1e-9, (p.name, k, i)
            assert np.array_equal(s.scales[:k], upper_only.scales)
            checked += 1
    assert checked > 3000


def test_remark_1_feasible_problems_equal_task_priority(solved):
    """Where eqs. (2)-(3) never leave the box (after any level), SNS is eqs. (2)-(3)."""
    checked = 0
    for p, s in solved:
        stages = [task_priority(_truncated(p, k))[0] for k in range(1, p.levels + 1)]
        qdd = stages[-1]
        if all(np.all(p.lower < q) and np.all(q < p.upper) for q in stages):
            np.testing.assert_allclose(s.qdd, qdd, atol=1e-9 * (1 + np.abs(qdd).max()), rtol=0)
            assert np.all(s.scales == 1.0) and s.status == "optimal"
            checked += 1
    assert checked > 500
