"""The SNS family and the task-priority baselines answer honestly (docs/honesty.md) on 1,000
seeded problems of each of the ``random``, ``lwr`` and ``hard`` sets; ``sns-fast`` gives the
answers of ``sns`` within the bound of docs/methods.md (*sns and sns-fast*); ``sns-optimal``
keeps strict priority and the box; a task the null space cannot move gets scale 0; extreme
inputs give no NaN and no error.

The solved runs are shared by the tests through module-scoped fixtures (each method solves
each set once).
"""

import numpy as np
import pytest
from helpers import command_bound, kept_conditioning

from sns_vs_qp import solve
from sns_vs_qp.honesty import check
from sns_vs_qp.methods.registry import method_info
from sns_vs_qp.metrics import priority_kept, task_error
from sns_vs_qp.problem import Problem, Task
from sns_vs_qp.problem_sets import make_set
from sns_vs_qp.tolerances import SNS_ACCURACY, SNS_RANK_RTOL, VALUE_LIMIT

COUNT = 1000
SEED = 2029
SETS = ("random", "lwr", "hard")
DIRECTION_METHODS = ("sns", "sns-fast", "sns-optimal", "tp-scaled")
SLOW = pytest.mark.slow


@pytest.fixture(scope="module")
def problems():
    return {name: list(make_set(name, count=COUNT, seed=SEED)) for name in SETS}


@pytest.fixture(scope="module")
def solved(problems):
    """``solved(method, set_name)``: the method's answers on the set, solved once per module."""
    cache = {}

    def get(method, set_name):
        if (method, set_name) not in cache:
            cache[method, set_name] = [solve(p, method) for p in problems[set_name]]
        return cache[method, set_name]

    return get


def _dishonest(problem_list, solutions, method):
    info = method_info(method)
    found = []
    for p, sol in zip(problem_list, solutions):
        verdicts = check(p, sol, info.aim, info.keeps_box, info.accuracy, sol.level_qdd)
        failed = [v for v in verdicts if not v.honest]
        if failed:
            found.append((p.name, failed[0].clause, failed[0].value, failed[0].bound))
    return found


@pytest.mark.parametrize("method", ["sns", "sns-fast", "sns-optimal", "tp-scaled", "tp-clip"])
@SLOW
def test_every_answer_is_honest(problems, solved, method):
    """Every level reported executed achieves its scale (eq. 1, or eq. 11 in the null space of
    the levels above) and the command is in the box, to the method's accuracy (1e-9); tp-clip,
    which promises only the box, is held to the box."""
    for set_name in SETS:
        bad = _dishonest(problems[set_name], solved(method, set_name), method)
        assert not bad, f"{method} on {set_name}: {len(bad)} dishonest answers, first {bad[:3]}"


@SLOW
def test_sns_fast_gives_the_answers_of_sns(problems, solved):
    """Scales to 1e-9; commands to ``1e-9 cond_kept (1 + max_k |xdd_k|)`` (docs/methods.md)."""
    for set_name in SETS:
        pairs = zip(problems[set_name], solved("sns", set_name), solved("sns-fast", set_name))
        for p, ref, fast in pairs:
            assert np.max(np.abs(ref.scales - fast.scales)) <= SNS_ACCURACY, (set_name, p.name, ref.scales,
                                                                                fast.scales)
            assert kept_conditioning(p) <= 1.0 / SNS_RANK_RTOL * (1.0 + 1e-9)
            assert np.linalg.norm(ref.qdd - fast.qdd) <= command_bound(p), (set_name, p.name)
            assert ref.status == fast.status


def _priority_broken(p: Problem, sol) -> list[int]:
    """The levels whose task error the levels below changed (stack cut after the level)."""
    broken = []
    for k in range(p.levels - 1):
        task = p.tasks[k]
        size = np.linalg.norm(task.xdd) + np.linalg.norm(task.drift)
        if not priority_kept(task_error(task, sol.qdd), task_error(task, sol.level_qdd[k]), size):
            broken.append(k)
    return broken


@SLOW
def test_sns_optimal_keeps_priority_and_the_box(problems, solved):
    """Strict priority on every problem, levels at scale 0 included (``level_qdd[k]`` is the
    answer to the stack cut after k), and the box to 1e-9."""
    for set_name in SETS:
        for p, sol in zip(problems[set_name], solved("sns-optimal", set_name)):
            assert not _priority_broken(p, sol), (set_name, p.name, sol.scales)
            excess = np.maximum(p.lower - sol.qdd, sol.qdd - p.upper)
            assert np.all(excess <= SNS_ACCURACY * (1.0 + np.maximum(np.abs(p.lower), np.abs(p.upper)))), p.name


@SLOW
def test_sns_optimal_reports_scale_zero_on_the_hard_set(problems, solved):
    """The priority test above is not vacuous: the hard set has levels at scale 0 under
    executed ones, whose error the levels below would otherwise change."""
    zero_under = sum(1 for sol in solved("sns-optimal", "hard")
                     if np.any(sol.scales[:-1] == 0.0) and np.any(sol.scales[1:] > 0.0))
    assert zero_under >= 50


def _tiny_task_problem(J2: np.ndarray, xdd2: np.ndarray) -> Problem:
    n = 4
    return Problem([Task(np.eye(2, n), np.array([0.3, 0.2])), Task(J2, xdd2)], -np.ones(n), np.ones(n))


@pytest.mark.parametrize("method", DIRECTION_METHODS)
@pytest.mark.parametrize("size", [0.0, 1e-9, 0.1 * SNS_RANK_RTOL])
def test_a_task_the_null_space_cannot_move_gets_scale_zero(method, size):
    """``J_2`` of norm 0, 1e-9 or below the rank cut-off, ``xdd_2 != 0``: nothing of the task
    can be done; the level reports scale 0, the status is not ``optimal``, the command is the
    first level's."""
    J2 = np.zeros((2, 4))
    J2[0, 2] = J2[1, 3] = size
    sol = solve(_tiny_task_problem(J2, np.array([1.0, -1.0])), method)
    assert sol.scales.tolist() == [1.0, 0.0]
    assert sol.status == "scaled"
    np.testing.assert_allclose(sol.qdd, [0.3, 0.2, 0.0, 0.0], atol=1e-12)


@pytest.mark.parametrize("method", DIRECTION_METHODS)
def test_a_small_task_above_the_cut_off_is_followed(method):
    """The rank rule is not broader than it says: ``J_2 = 1e-3`` (above ``SNS_RANK_RTOL``) is
    kept, and Algorithm 2 scales it to the box, ``s_2 = 1e-3``; a task asking nothing of a zero
    Jacobian is met (scale 1)."""
    J2 = np.zeros((2, 4))
    J2[0, 2] = J2[1, 3] = 1e-3
    sol = solve(_tiny_task_problem(J2, np.array([1.0, -1.0])), method)
    np.testing.assert_allclose(sol.scales, [1.0, 1e-3], rtol=1e-9)
    nothing = solve(_tiny_task_problem(np.zeros((2, 4)), np.zeros(2)), method)
    assert nothing.scales.tolist() == [1.0, 1.0] and nothing.status == "optimal"


def _extreme_problem(rng: np.random.Generator, kind: int) -> Problem:
    """|xdd| up to VALUE_LIMIT, |J| from 1e-3 to 1e3, and boxes of four kinds: +-VALUE_LIMIT,
    width 0, without 0, widths from 1e-12 to 1e12."""
    n = int(rng.integers(2, 8))
    tasks = []
    for _ in range(int(rng.integers(1, 4))):
        J = rng.standard_normal((int(rng.integers(1, n)), n)) * 10.0 ** rng.uniform(-3, 3)
        tasks.append(Task(J, np.clip(rng.standard_normal(len(J)) * 10.0 ** rng.uniform(0, 12), -VALUE_LIMIT,
                                     VALUE_LIMIT)))
    if kind == 0:
        lower, upper = np.full(n, -VALUE_LIMIT), np.full(n, VALUE_LIMIT)
    elif kind == 1:
        lower = upper = rng.uniform(-5.0, 5.0, n)
    elif kind == 2:
        low = rng.uniform(0.1, 2.0, n)
        high = low + rng.uniform(0.0, 3.0, n)
        flip = rng.random(n) < 0.5
        lower, upper = np.where(flip, -high, low), np.where(flip, -low, high)
    else:
        width = 10.0 ** rng.uniform(-12, 12, n)
        lower, upper = -width * rng.random(n), width * rng.random(n)
    return Problem(tasks, lower, upper)


@pytest.fixture(scope="module")
def extreme_problems():
    rng = np.random.default_rng(5)
    return [_extreme_problem(rng, i % 4) for i in range(400)]


@pytest.mark.parametrize("method", ["sns-fast", "tp-scaled", "tp-clip"] + [pytest.param(m, marks=SLOW)
                                                                         for m in ("sns", "sns-optimal")])
def test_extreme_inputs_give_finite_honest_answers(extreme_problems, method):
    """No exception, no NaN, and honest (the same clauses as above)."""
    solutions = [solve(p, method) for p in extreme_problems]
    assert all(np.all(np.isfinite(s.qdd)) and np.all(np.isfinite(s.scales)) for s in solutions)
    bad = _dishonest(extreme_problems, solutions, method)
    assert not bad, f"{method}: {len(bad)} dishonest, first {bad[:3]}"


@pytest.mark.parametrize("method", DIRECTION_METHODS)
@pytest.mark.parametrize("width", [1e3, 1e6, 1e9, VALUE_LIMIT])
def test_a_wide_box_does_not_stop_a_feasible_stack(method, width):
    """Honesty is not bought by refusing: two independent tasks in a box of +-width are both
    done at scale 1 however wide the box (the priority guard, not a worst case over the box,
    holds the levels above)."""
    rng = np.random.default_rng(0)
    tasks = [Task(rng.standard_normal((2, 4)), np.ones(2)), Task(rng.standard_normal((1, 4)), np.ones(1))]
    sol = solve(Problem(tasks, np.full(4, -width), np.full(4, width)), method)
    assert sol.scales.tolist() == [1.0, 1.0] and sol.status == "optimal"
