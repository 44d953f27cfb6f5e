"""The answer format: the status that the scales give."""

import numpy as np
import pytest

from sns_vs_qp.errors import MethodError
from sns_vs_qp.solution import Solution, Status, status_from_scales


@pytest.mark.parametrize("scales, status", [
    ([1.0, 1.0], "optimal"),
    ([1.0, 0.5], "scaled"),
    ([1.0, 0.0], "scaled"),
    ([0.0, 0.0], "infeasible"),
    ([0.0, -0.0], "infeasible"),
    ([np.nan, 1.0], "scaled"),  # NaN is neither 1 nor positive
    ([np.nan], "infeasible"),
    ([1e-300], "scaled"),
    ([], "optimal"),
])
def test_the_scales_give_the_status_optimal_scaled_or_infeasible(scales, status):
    assert status_from_scales(np.array(scales, dtype=float)) == status
    assert status_from_scales(scales) == status  # any sequence of numbers


def test_a_status_string_is_taken_as_its_status():
    solution = Solution(qdd=[0.0], scales=[1.0], status="timeout", method="m", solve_time=0.0)
    assert solution.status is Status.TIMEOUT and solution.status == "timeout"
    assert not solution.has_command
    assert Solution(qdd=[0.0], scales=[0.5], status=Status.SCALED, method="m", solve_time=0.0).has_command


def test_an_unknown_status_is_a_method_error_naming_it():
    with pytest.raises(MethodError, match="Solution.status: 'done' is not one of optimal, scaled"):
        Solution(qdd=[0.0], scales=[1.0], status="done", method="m", solve_time=0.0)
