"""The answer format: the status that the scales give."""

import numpy as np
import pytest

from sns_vs_qp.solution import status_from_scales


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
