"""The command after each level (``Solution.level_qdd``), which the runner's priority
metric uses instead of solving the cut stacks again: it must be the answer to the stack cut
after that level, for every method that reports it."""

import numpy as np
import pytest

from sns_vs_qp import Problem, solve
from sns_vs_qp.problem_sets import make_set

METHODS = [("qp-cascade", {"backend": "quadprog"}), ("qp-lexls", {}), ("sns", {}), ("sns-optimal", {}),
           ("sns-fast", {}), ("tp-scaled", {}), ("tp-clip", {})]


@pytest.fixture(scope="module")
def problems():
    return list(make_set("random", 150, 31)) + list(make_set("lwr", 150, 31))


@pytest.mark.slow
@pytest.mark.parametrize(("method", "options"), METHODS)
def test_the_command_after_each_level_is_the_answer_to_the_cut_stack(problems, method, options):
    compared = 0
    for p in problems:
        full = solve(p, method, **options)
        for k in range(p.levels - 1):
            cut = solve(Problem(tasks=p.tasks[: k + 1], lower=p.lower, upper=p.upper), method, **options)
            np.testing.assert_allclose(full.level_qdd[k], cut.qdd, atol=1e-12, rtol=0)
            compared += 1
        np.testing.assert_array_equal(full.level_qdd[-1], full.qdd)
    assert compared > 300
