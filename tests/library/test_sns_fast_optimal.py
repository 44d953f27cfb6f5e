"""sns-fast with ``optimal=True`` gives the answers of sns-optimal: the vertex step compiled
into sns-fast's kernel (docs/methods.md, *sns-fast with optimal=True*) takes the same
decisions, so that scales agree to 1e-9, commands within the bound of sns and sns-fast, and
the passes and the joints enabled again (``extras["releases"]``) are the same counts, on
thousands of seeded problems of the random, hard and lwr sets and on sweep problems of 28
and 100 joints, but for a tie that round-off decides (the same answer by another path, at
most ``TIE_SHARE`` of a set; docs/tests.md). Without the option, sns-fast is sns."""

import numpy as np
import pytest
from helpers import TIE_SHARE, compare_family, decision_difference

from sns_vs_qp import solve
from sns_vs_qp.problem_sets import make_set
from sns_vs_qp.problem_sets.random import random_set
from sns_vs_qp.problem_sets.sweep import sweep_set


def _compare(problems):
    """``compare_family`` of ``sns-fast`` with ``optimal=True`` against ``sns-optimal``."""
    problems = list(problems)
    differences, ties, releases = compare_family(problems, lambda p: solve(p, "sns-optimal"),
                                                 lambda p: solve(p, "sns-fast", optimal=True))
    assert not differences, f"{len(differences)} of {len(problems)}: {differences[:5]}"
    assert len(ties) <= TIE_SHARE * len(problems), f"{len(ties)} of {len(problems)} take another path: {ties[:5]}"
    assert releases > 0  # the vertex step did enable joints again


def test_equals_sns_optimal_on_random_problems():
    _compare(random_set(count=100, seed=5))


@pytest.mark.slow
@pytest.mark.parametrize(("name", "count"), [("random", 2000), ("hard", 500), ("lwr", 500)])
def test_equals_sns_optimal_on_the_sets(name, count):
    _compare(make_set(name, count, 11))


@pytest.mark.slow
@pytest.mark.parametrize(("n", "count"), [(28, 40), (100, 6)])
def test_equals_sns_optimal_on_large_problems(n, count):
    """Tens of saturations per level, and releases among them: the factorisations computed
    anew without a joint enabled again stay those of sns-optimal."""
    _compare(sweep_set(n=n, count=count, seed=3).problems)


def test_with_optimal_a_level_sns_leaves_short_reaches_sns_optimals_scale(release_problem):
    """Random problem (3, 37) (``release_problem``, as in tests/library/test_sns_optimal.py):
    plain sns-fast stops where sns does, with ``optimal=True`` it enables a joint again and
    reaches sns-optimal's scale."""
    problem = release_problem
    plain = solve(problem, "sns-fast")
    assert plain.scales[0] < 0.81155183 - 1e-5 and "releases" not in plain.extras
    sol = solve(problem, "sns-fast", optimal=True)
    np.testing.assert_allclose(sol.scales[0], 0.81155183, atol=1e-8)
    assert sol.extras["releases"] >= 1
    assert decision_difference(problem, solve(problem, "sns-optimal"), sol) is None


@pytest.mark.parametrize("max_passes", [0, 1, 3, 9])
def test_the_pass_cap_bounds_the_passes_and_gives_sns_optimals_answer(release_problem, max_passes):
    problem = release_problem
    sol = solve(problem, "sns-fast", optimal=True, max_passes=max_passes)
    assert sol.iterations <= max(max_passes, 1) * problem.levels  # (a configuration-space level is one pass)
    assert decision_difference(problem, solve(problem, "sns-optimal", max_passes=max_passes), sol) is None


def test_the_option_is_per_call(lwr_one_shape):
    """The work space of a shape serves both: plain calls after optimal ones are sns's answers,
    bit for bit those of a work space that never ran the vertex step; ``optimal=False`` and the
    cap ``n + 1`` are the defaults."""
    problems = lwr_one_shape
    first = [solve(p, "sns-fast") for p in problems]
    for p, before in zip(problems, first):
        solve(p, "sns-fast", optimal=True)
        for again in (solve(p, "sns-fast"), solve(p, "sns-fast", optimal=False, max_passes=p.n + 1)):
            assert again.level_qdd.tobytes() == before.level_qdd.tobytes()
            assert again.scales.tobytes() == before.scales.tobytes() and again.iterations == before.iterations
        assert decision_difference(p, solve(p, "sns"), before) is None
