"""qp-weighted: one weighted QP, held to scipy's bounded least squares, to the strict optimum
as the weight ratio grows, and to its options (docs/methods.md, *qp-weighted*)."""

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from sns_vs_qp import Problem, Task, solve
from sns_vs_qp.errors import MethodError
from sns_vs_qp.methods.qp.backends import installed_backends
from sns_vs_qp.metrics import task_error
from sns_vs_qp.problem_sets import make_set
from sns_vs_qp.tolerances import QP_ACCURACY, QP_EPS_ABS, QP_FIXED_WIDTH

pytestmark = pytest.mark.filterwarnings("error")

#: The weight ratio and damping of the comparison with lsq_linear: its stacked system has a
#: condition number of at most 6e4 on the sets there, where lsq_linear is accurate.
RATIO, DAMPING = 1e2, 1e-6
#: The exact active sets, whose command is the QP's optimum to round-off.
EXACT = ("quadprog", "daqp")
#: OSQP bounds its residuals by QP_EPS_ABS, not its duality gap: its cost above the optimum
#: (measured: at most 4.9e-9 on these problems).
OSQP_COST_GAP = 1e-8


def _stacked_optimum(problem: Problem, weights: np.ndarray, damping: float) -> tuple[np.ndarray, float]:
    """The bounded least squares of the weighted stack by lsq_linear, and its cost: the rows
    ``[sqrt(w_k) J_k / c_k; sqrt(damping) I / B] qdd ~ [sqrt(w_k) (xdd_k - drift_k) / c_k; 0]``
    over the joints whose box is wider than QP_FIXED_WIDTH (the others at its middle), ``c_k``
    the largest entry of ``xdd_k`` and of the drift the free joints must make, ``B`` the
    largest bound; the cost ``1/2 (sum_k w_k |r_k / c_k|^2 + damping |qdd / B|^2)``."""
    lo, up = problem.lower, problem.upper
    fixed = up - lo <= QP_FIXED_WIDTH * max(-lo.min(), up.max())
    qdd = np.where(fixed, 0.5 * (lo + up), 0.0)
    free = ~fixed
    if not free.any():
        return qdd, 0.0
    B = max(-lo[free].min(), up[free].max())
    rows, rhs, sizes = [], [], []
    for w, task in zip(weights, problem.tasks):
        g = -task.drift - task.J @ qdd
        c = max(np.abs(task.xdd).max(), np.abs(g).max()) or 1.0
        sizes.append(c)
        rows.append(np.sqrt(w) / c * task.J[:, free])
        rhs.append(np.sqrt(w) / c * (task.xdd + g))
    rows.append(np.sqrt(damping) / B * np.eye(int(free.sum())))
    rhs.append(np.zeros(int(free.sum())))
    A, b = np.vstack(rows), np.concatenate(rhs)
    qdd[free] = lsq_linear(A, b, bounds=(lo[free], up[free]), method="bvls", tol=1e-14).x

    def cost(command):
        terms = [w * np.sum(((t.J @ command + t.drift - t.xdd) / c) ** 2)
                 for w, t, c in zip(weights, problem.tasks, sizes)]
        return 0.5 * (sum(terms) + damping * np.sum((command[free] / B) ** 2))

    return qdd, cost


def _problems(total):
    """``total`` problems across random, lwr and hard."""
    share = total // 3
    return [p for kind, count in (("random", total - 2 * share), ("lwr", share), ("hard", share))
            for p in make_set(kind, count, 7)]


def _differences(problems, backend):
    worst = []
    for p in problems:
        weights = RATIO ** -np.arange(p.levels, dtype=float)
        sol = solve(p, "qp-weighted", backend=backend, ratio=RATIO, damping=DAMPING)
        if not sol.has_command:  # a backend that failed claims nothing
            continue
        qdd, cost = _stacked_optimum(p, weights, DAMPING)
        worst.append((float(np.linalg.norm(sol.qdd - qdd) / (1.0 + np.linalg.norm(qdd))),
                      0.0 if cost == 0.0 else cost(sol.qdd) - cost(qdd), p.name))
    return worst


def test_equals_bounded_least_squares_on_1000_problems():
    """quadprog's command is lsq_linear's to 1e-6 relative to 1 + |qdd| (measured: 2e-10)."""
    worst = _differences(_problems(1000), "quadprog")
    assert len(worst) == 1000
    bad = [w for w in worst if w[0] > 1e-6]
    assert not bad, bad[:5]


@pytest.mark.slow
@pytest.mark.parametrize("backend", [b for b in installed_backends() if b != "quadprog"])
def test_other_backends_against_bounded_least_squares(backend):
    """On every backend the QP's cost is lsq_linear's optimum to QP_EPS_ABS, the duality gap the
    backends are asked for; an exact active set's command is its optimum to 1e-6. The others'
    is not: the cost curves by ``damping`` alone along directions the tasks hardly see, where a
    gap of QP_EPS_ABS leaves the command free by ``sqrt(2 QP_EPS_ABS / damping)`` (4e-2). An
    answer without a command is left out (piqp stops at its iteration cap on one problem)."""
    worst = _differences(_problems(300), backend)
    assert len(worst) >= 299
    assert max(w[1] for w in worst) <= (OSQP_COST_GAP if backend == "osqp" else QP_EPS_ABS)
    if backend in EXACT:
        bad = [w for w in worst if w[0] > 1e-6]
        assert not bad, bad[:5]


def _conflicting(seed):
    """Two levels of two rows on four joints that no command meets together: level 2 shares
    level 1's first row and asks 0.5 more of it; level 1 alone is met inside the box."""
    rng = np.random.default_rng(seed)
    J1 = rng.standard_normal((2, 4))
    drift = 0.1 * rng.standard_normal(2)
    x1 = J1 @ rng.uniform(-0.5, 0.5, 4) + drift
    J2 = np.vstack([J1[0], rng.standard_normal(4)])
    x2 = np.array([x1[0] - drift[0] + 0.5, rng.uniform(-0.5, 0.5)])
    return Problem(tasks=(Task(J1, x1, drift), Task(J2, x2)), lower=-np.ones(4), upper=np.ones(4),
                   name=f"conflict-{seed}")


@pytest.mark.parametrize("seed", range(10))
def test_level_one_error_falls_to_the_strict_optimum(seed):
    """As ``ratio`` grows over 1e1 ... 1e8 the level-1 error does not grow (to QP_ACCURACY) and
    reaches the strict optimum, qp-lexls's level-1 error, to 1e-6 (1 + |xdd_1|)."""
    p = _conflicting(seed)
    first = p.tasks[0]
    bound = QP_ACCURACY * (1.0 + np.linalg.norm(first.xdd))
    strict_qdd = solve(p, "qp-lexls").qdd
    strict = task_error(first, strict_qdd)
    assert task_error(p.tasks[1], strict_qdd) > 0.1  # the levels conflict
    errors = [task_error(first, solve(p, "qp-weighted", ratio=10.0**e, damping=1e-12).qdd) for e in range(1, 9)]
    assert errors[0] > strict + 1e-3  # a low ratio gives level 1 away
    assert all(b <= a + bound for a, b in zip(errors, errors[1:])), errors
    assert errors[-1] <= strict + bound, (errors[-1], strict)


@pytest.mark.parametrize("options, name", [
    ({"weights": [1.0]}, "weights"),
    ({"weights": [1.0, 0.0]}, "weights"),
    ({"weights": [1.0, -1.0]}, "weights"),
    ({"weights": [1.0, float("nan")]}, "weights"),
    ({"weights": "1, 2"}, "weights"),
    ({"weights": [None, []]}, "weights"),
    ({"weights": [1.0, [2.0]]}, "weights"),
    ({"weights": np.ones((2, 1))}, "weights"),
    ({"damping": 0.0}, "damping"),
    ({"damping": -1e-6}, "damping"),
    ({"ratio": 0.5}, "ratio"),
])
def test_option_errors_name_the_option(options, name):
    with pytest.raises(MethodError, match=name):
        solve(_conflicting(0), "qp-weighted", **options)


def test_weights_win_over_ratio_and_are_normalised():
    p = _conflicting(1)
    a = solve(p, "qp-weighted", weights=[5e3, 5.0], ratio=7.0)
    b = solve(p, "qp-weighted", ratio=1e3)
    assert a.extras["weights"] == [1.0, 1e-3]
    np.testing.assert_allclose(a.qdd, b.qdd, rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", range(10))
def test_hard_first_meets_level_one(seed):
    """``hard_first``: level 1 met to QP_ACCURACY where the box allows, level 2 weighted."""
    p = _conflicting(seed)
    sol = solve(p, "qp-weighted", hard_first=True)
    first = p.tasks[0]
    assert task_error(first, sol.qdd) <= QP_ACCURACY * (1.0 + np.linalg.norm(first.xdd))
    assert sol.scales[0] == pytest.approx(1.0, abs=QP_ACCURACY)
    assert np.all(sol.qdd >= p.lower) and np.all(sol.qdd <= p.upper)


def test_hard_first_infeasible_says_so():
    """A level 1 no command of the box meets: ``infeasible``, every scale 0, the point of the
    box nearest to 0."""
    p = _conflicting(2)
    far = Problem(tasks=(Task(p.tasks[0].J, 1e3 * np.ones(2)), p.tasks[1]), lower=p.lower + 0.5, upper=p.upper)
    sol = solve(far, "qp-weighted", hard_first=True)
    assert sol.status == "infeasible"
    np.testing.assert_array_equal(sol.scales, [0.0, 0.0])
    np.testing.assert_array_equal(sol.qdd, np.full(4, 0.0).clip(far.lower, far.upper))
