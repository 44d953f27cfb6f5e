"""sns-optimal in closed loop: over the full 8 s runs of S2 and S4 (Sect. VII), no command
leaves the joint limits, as for sns (tests/experiments/test_closed_loop.py). Its level loop is the one of
sns, with sns's acceptance rule: a pass whose command cancels to a point off the box is never
kept (without it, S2 left the box by 8.6e-7 and the hardware clipped 89 samples; S4 had 3
clipped samples)."""

import pytest

from sns_vs_qp.closed_loop.simulation import run_scenario
from sns_vs_qp.tolerances import LIMIT_VIOLATION_TOL


@pytest.mark.slow
@pytest.mark.parametrize("name", ["S2", "S4"])
def test_sns_optimal_holds_every_joint_limit(name):
    summary = run_scenario(name, "sns-optimal").summary
    assert summary["max_bound_violation"] <= LIMIT_VIOLATION_TOL
    assert summary["clipped_steps"] == 0 and summary["stopped_steps"] == 0
