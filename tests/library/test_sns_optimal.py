"""sns-optimal reaches the largest scales: on seeded random problems against the
exact QP cascade, in the box, never below sns.

The reference is :func:`~sns_vs_qp.methods.qp.cascade.reference_solution` (``qp-cascade``
with ``exact=True``: per level the largest certified scale, the levels above frozen), compared on
:func:`~sns_vs_qp.methods.qp.cascade.comparable_levels` (up to the first configuration-space
level under a task level, where Algorithm 4 executes the projection of ``xdd_CS``, not
eq. (1) with ``J = I``, and up to the reference's first level not executed: below it the
largest scales depend on the value that level keeps). The 1,000 problems, their references
and sns's answers are the fixtures ``random_1000``, ``exact_references`` and ``sns_answers``
(tests/library/conftest.py).
"""

import numpy as np
import pytest

from sns_vs_qp import solve
from sns_vs_qp.methods.qp.cascade import comparable_levels, reference_solution
from sns_vs_qp.metrics import bound_violation
from sns_vs_qp.problem_sets.paper_4r import PAPER_4R_ANSWERS
from sns_vs_qp.tolerances import AGREE_TOL

RATE = 0.995  # the exact reference's scales reached on at least 99.5 % of the problems


def reference_scales(problem, reference) -> np.ndarray:
    """The exact cascade's scales on the comparable levels (NaN below them), down to the first
    level it does not execute (scale 0), that level included (``comparable_levels``): below such
    a level the largest scales depend on which optimal command the levels above chose, so they
    are no property of the problem (docs/qp.md, *Reading the table*; docs/methods.md, *A level
    that cannot be followed*; tests/library/test_sns_family_honesty.py holds sns-optimal's
    priority); ``reference`` is :func:`reference_solution` of ``problem``."""
    scales = np.full(problem.levels, np.nan)
    k = comparable_levels(problem, reference)
    scales[:k] = reference.scales[:k]
    return scales


def _reaches(scales: np.ndarray, reference: np.ndarray) -> bool:
    compared = ~np.isnan(reference)
    return bool(np.all(np.abs(scales[compared] - reference[compared]) <= AGREE_TOL))


@pytest.fixture(scope="module")
def solved(random_1000, sns_answers):
    return [(p, solve(p, "sns-optimal"), ref) for p, ref in zip(random_1000, sns_answers, strict=True)]


@pytest.mark.slow
def test_reaches_the_exact_references_scales_on_995_in_1000(solved, exact_references):
    short = [p.name for (p, sol, _), reference in zip(solved, exact_references, strict=True)
             if not _reaches(sol.scales, reference_scales(p, reference))]
    count = len(solved)
    assert 1.0 - len(short) / count >= RATE, f"{len(short)} of {count} off the reference: {short[:10]}"


@pytest.mark.slow
def test_never_leaves_the_box(solved):
    worst = max(bound_violation(p, sol.qdd) / (1 + np.max(np.abs(p.upper - p.lower))) for p, sol, _ in solved)
    assert worst <= 1e-9


@pytest.mark.slow
def test_scales_in_unit_interval_and_passes_bounded(solved):
    for p, sol, _ in solved:
        assert np.all((sol.scales >= 0.0) & (sol.scales <= 1.0))
        assert sol.iterations <= p.levels * 2 * (p.n + 1)


@pytest.mark.slow
def test_never_below_sns_and_sns_where_sns_executes_everything(solved):
    """Lexicographically (the first task level that differs decides) never below sns; where
    sns executes every level at scale 1, the same command."""
    for p, sol, ref in solved:
        task = [k for k, t in enumerate(p.tasks) if not t.is_configuration_space]
        differ = [k for k in task if abs(sol.scales[k] - ref.scales[k]) > AGREE_TOL]
        assert not differ or sol.scales[differ[0]] > ref.scales[differ[0]], p.name
        if ref.status == "optimal":
            assert sol.status == "optimal"
            np.testing.assert_allclose(sol.qdd, ref.qdd, rtol=0, atol=1e-12)


def test_a_level_sns_leaves_below_its_largest_scale_is_reached_by_a_release(release_problem):
    """Random problem (3, 37): SNS stops at 0.811496 when the eighth saturation costs the
    rank; the check there finds a saturated joint of the wrong sign, enables it again, and
    the loop goes on to the largest scale."""
    problem = release_problem
    reference = reference_scales(problem, reference_solution(problem))
    assert solve(problem, "sns").scales[0] < reference[0] - 1e-5
    sol = solve(problem, "sns-optimal")
    np.testing.assert_allclose(sol.scales[0], reference[0], atol=AGREE_TOL)
    np.testing.assert_allclose(sol.scales[0], 0.81155183, atol=1e-8)
    assert sol.extras["releases"] >= 1


def test_the_pass_cap_bounds_the_passes_and_keeps_the_box(release_problem):
    problem = release_problem
    sol = solve(problem, "sns-optimal", max_passes=3)
    assert sol.iterations <= 3 * problem.levels
    assert bound_violation(problem, sol.qdd) <= 1e-9


def test_paper_4r_gives_the_answer_of_sns(paper_4r):
    qdd, scales = PAPER_4R_ANSWERS["sns"]
    sol = solve(paper_4r, "sns-optimal")
    np.testing.assert_allclose(sol.qdd, qdd, atol=1e-12)
    np.testing.assert_array_equal(sol.scales, scales)
