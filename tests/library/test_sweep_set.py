"""The sweep's problem set (``make_set("sweep")``, docs/sweep.md): the documented stacks, a
problem that depends only on its seed and index, the axes that fix levels, task sizes and box
width, a feasible stack the reference executes at its known scale or more, wrong parameters
named."""

import numpy as np
import pytest

from sns_vs_qp import solve
from sns_vs_qp.errors import ProblemError
from sns_vs_qp.problem_sets import make_set
from sns_vs_qp.tolerances import AGREE_TOL


@pytest.mark.parametrize("n", [7, 28, 100])
def test_the_sweep_set_draws_the_documented_stacks(n):
    problems = make_set("sweep", 200, 3, n=n)
    m_max = max(1, n // 6)
    assert all(p.n == n and 2 <= p.levels <= 4 and all(1 <= m <= m_max for m in p.sizes) for p in problems)
    assert {p.levels for p in problems} == {2, 3, 4}
    assert {m for p in problems for m in p.sizes} == set(range(1, m_max + 1))
    feasible = sum(p.meta["kind"] == "feasible" for p in problems)
    assert 70 <= feasible <= 130  # half of 200, binomial: 5 standard deviations either way
    widths = np.concatenate([p.upper - p.lower for p in problems])  # w (u + l), u, l in [0.5, 1.5], w in [0.5, 5]
    assert 0.5 <= widths.min() and widths.max() <= 3 * 5.0 and widths.max() > 3 * 4.0


def test_a_sweep_problem_depends_only_on_its_seed_and_index():
    few, many = make_set("sweep", 3, 5, n=14), make_set("sweep", 9, 5, n=14)
    for a, b in zip(few, many):
        assert a.to_dict() == b.to_dict()
    assert make_set("sweep", 3, 6, n=14)[0].to_dict() != few[0].to_dict()


def test_the_sweep_axes_fix_levels_task_sizes_and_box_width():
    problems = make_set("sweep", 30, 0, n=28, levels_min=3, levels_max=3, task_size_min=2, task_size_max=2,
                        box_width_min=1.5, box_width_max=1.5)
    assert all(p.sizes == (2, 2, 2) for p in problems)
    widths = np.concatenate([p.upper - p.lower for p in problems])  # 1.5 (u + l), u, l in [0.5, 1.5]
    assert 1.5 - 1e-12 <= widths.min() and widths.max() <= 3 * 1.5 + 1e-12


def test_a_feasible_sweep_stack_is_executed_by_the_reference_at_its_known_scale_or_more():
    problems = [p for p in make_set("sweep", 8, 2, n=14) if p.meta["kind"] == "feasible"]
    assert len(problems) == 4
    for p in problems:
        scales = solve(p, "qp-cascade", exact=True).scales
        assert scales[0] >= p.meta["s_min"] - AGREE_TOL


@pytest.mark.parametrize("params, words", [
    ({"n": 0}, ["n", "0"]),
    ({"levels_min": 3, "levels_max": 2}, ["levels_min", "3", "2"]),
    ({"task_size_min": 5}, ["task_size_min", "5"]),
    ({"n": 10, "levels_max": 200}, ["10 n"]),
    ({"box_width_min": 0.0}, ["box_width_min"]),
    ({"share_feasible": 1.5}, ["share_feasible", "1.5"]),
])
def test_wrong_sweep_parameters_are_named(params, words):
    with pytest.raises(ProblemError) as raised:
        make_set("sweep", 2, 0, **params)
    assert all(w in str(raised.value) for w in words)
