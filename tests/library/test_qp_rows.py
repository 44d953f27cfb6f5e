"""The QP methods take a problem's rows ``G qdd <= h`` exactly (docs/qp.md, *Rows*): every
backend adapter, the torque rows of the lwr-torque set, rows the box implies."""

from __future__ import annotations

import numpy as np
import pytest

from sns_vs_qp import Problem, solve
from sns_vs_qp.methods.qp.backends import LevelQP, installed_backends, solve_level_qp
from sns_vs_qp.methods.qp.certificates import dual_bound, farkas_margin, violation
from sns_vs_qp.methods.registry import method_info
from sns_vs_qp.problem_sets import make_set
from sns_vs_qp.tolerances import CERTIFIED_FEASIBILITY, QP_ACCURACY

#: The methods that take rows, with the options tested: (method, options).
TAKING_ROWS = [
    ("qp-cascade", {}),
    ("qp-cascade", {"backend": "quadprog"}),
    ("qp-cascade", {"backend": "clarabel", "exact": True}),
    ("qp-lexls", {}),
    ("qp-weighted", {}),
    ("daqp-hier", {}),
]
#: Those that put level 1 first (``qp-weighted`` trades it for the levels below by weight).
LEVEL_1_FIRST = {"qp-cascade", "qp-lexls", "daqp-hier"}
#: On the torque set the cascade on daqp stands for the default backend: proxqp stops at its
#: iteration cap on level 1 of one problem, with or without the rows (on its box alone too).
ON_TORQUE = [("qp-cascade", {"backend": "daqp"}), *TAKING_ROWS[1:]]


def label(entry) -> str:
    name, options = entry
    return name + "".join(f"[{k}={v}]" for k, v in options.items())


def in_box(problem: Problem, qdd: np.ndarray) -> bool:
    """``qdd`` in the box to round-off (the command is ``B x``, ``x`` projected on ``lower / B``)."""
    slack = 1e-14 * (1.0 + np.maximum(np.abs(problem.lower), np.abs(problem.upper)))
    return bool(np.all(problem.lower - slack <= qdd) and np.all(qdd <= problem.upper + slack))


def row_qp() -> LevelQP:
    """``min 1/2 |x - (2, 2)|^2`` over ``x_1 + x_2 <= 1``, ``x_1 - x_2 <= 0.5`` and the box
    ``[-5, 5]^2``: ``x = (0.5, 0.5)``, multipliers ``(1.5, 0)`` on the rows."""
    return LevelQP(P=np.eye(2), q=-2.0 * np.ones(2), A=None, b=None, C=None, c_lower=None, c_upper=None,
                   lb=-5.0 * np.ones(2), ub=5.0 * np.ones(2), G=np.array([[1.0, 1.0], [1.0, -1.0]]),
                   h=np.array([1.0, 0.5]))


@pytest.mark.parametrize("backend", installed_backends())
def test_every_backend_takes_one_sided_rows_with_their_multipliers(backend):
    qp = row_qp()
    result = solve_level_qp(qp, backend, 1.0)
    assert result.status == "optimal"
    assert result.x == pytest.approx([0.5, 0.5], abs=1e-7)
    assert result.z_g == pytest.approx([1.5, 0.0], abs=1e-6)
    assert result.z_box == pytest.approx([0.0, 0.0], abs=1e-6)
    assert violation(qp, result.x) <= 1e-9
    # weak duality with the rows' multipliers: min -x_1 over the rows and the box is -0.75
    assert dual_bound(qp, np.array([-1.0, 0.0]), None, None, np.array([0.5, 0.5])) == pytest.approx(-0.75)


def test_a_farkas_certificate_on_the_rows_proves_them_infeasible():
    qp = row_qp()
    qp.h = np.array([-20.0, 0.5])  # x_1 + x_2 <= -20 misses the box [-5, 5]^2
    assert farkas_margin(qp, None, None, np.array([1.0, 0.0])) > CERTIFIED_FEASIBILITY
    assert farkas_margin(qp, None, None, None) == -np.inf


@pytest.fixture(scope="module")
def torque_set() -> list[Problem]:
    return list(make_set("lwr-torque", 200, 0))


@pytest.fixture(scope="module")
def sns_scales(torque_set) -> np.ndarray:
    return np.array([solve(problem, "sns").scales[0] for problem in torque_set])


@pytest.mark.parametrize("entry", ON_TORQUE, ids=label)
def test_the_qp_methods_meet_the_torque_rows_and_keep_level_1_above_sns(entry, torque_set, sns_scales):
    name, options = entry
    assert method_info(name).takes_rows
    for problem, sns_scale in zip(torque_set, sns_scales, strict=True):
        got = solve(problem, name, **options)
        assert "box" not in got.extras, problem.name  # the rows, not the inner box
        excess = problem.G @ got.qdd - problem.h
        assert np.all(excess <= QP_ACCURACY * (1.0 + np.abs(problem.h))), (problem.name, excess.max())
        assert in_box(problem, got.qdd), problem.name
        if name in LEVEL_1_FIRST:
            assert got.scales[0] >= sns_scale - 1e-6, (problem.name, got.scales[0], sns_scale)


def with_cutting_rows(problem: Problem, rng: np.random.Generator) -> Problem:
    """``problem`` with 4 random rows that cut its box, and half the box inside them as the inner box."""
    G = rng.standard_normal((4, problem.n))
    middle, half = (problem.lower + problem.upper) / 2, (problem.upper - problem.lower) / 4
    inner_lower, inner_upper = middle - half, middle + half
    worst = np.maximum(G * inner_lower, G * inner_upper).sum(axis=1)
    h = worst + rng.uniform(0.0, 0.2, 4) * np.abs(worst).max()
    return Problem(problem.tasks, problem.lower, problem.upper, problem.name, problem.meta,
                   G=G, h=h, inner_lower=inner_lower, inner_upper=inner_upper)


@pytest.mark.parametrize("entry", TAKING_ROWS, ids=label)
def test_the_qp_methods_meet_rows_that_bind(entry):
    name, options = entry
    rng = np.random.default_rng(7)
    binding = 0
    for problem in [with_cutting_rows(p, rng) for kind in ("random", "lwr") for p in make_set(kind, 60, 6)]:
        got, sns = solve(problem, name, **options), solve(problem, "sns")
        excess = problem.G @ got.qdd - problem.h
        assert np.all(excess <= QP_ACCURACY * (1.0 + np.abs(problem.h))), (problem.name, excess.max())
        assert in_box(problem, got.qdd), problem.name
        binding += bool(np.any(excess >= -QP_ACCURACY * (1.0 + np.abs(problem.h))))
        if name in LEVEL_1_FIRST:
            assert got.scales[0] >= sns.scales[0] - 1e-6, (problem.name, got.scales[0], sns.scales[0])
    assert binding >= 10  # the rows hold some answers


def with_implied_rows(problem: Problem, rng: np.random.Generator) -> Problem:
    """``problem`` with 6 random rows far outside its box (each at twice its largest value on it)."""
    G = rng.standard_normal((6, problem.n))
    h = 2.0 * np.maximum(G * problem.lower, G * problem.upper).sum(axis=1) + 1.0
    return Problem(problem.tasks, problem.lower, problem.upper, problem.name, problem.meta, G=G, h=h)


@pytest.mark.parametrize("entry", TAKING_ROWS, ids=label)
def test_rows_the_box_implies_change_no_answer(entry):
    name, options = entry
    rng = np.random.default_rng(11)
    for problem in [*make_set("lwr", 40, 4), *make_set("random", 40, 4)]:
        rows = with_implied_rows(problem, rng)
        got, alone = solve(rows, name, **options), solve(problem, name, **options)
        assert got.status == alone.status, problem.name
        assert got.qdd == pytest.approx(alone.qdd, abs=QP_ACCURACY * (1.0 + np.abs(alone.qdd).max()))
        assert got.scales == pytest.approx(alone.scales, abs=QP_ACCURACY)
