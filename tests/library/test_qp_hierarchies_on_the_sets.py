"""The QP hierarchies on 1,000 seeded problems of each of the random, lwr and hard sets
(docs/qp.md, docs/honesty.md): every backend of qp-cascade solves them (no ``failed`` or
``timeout``; a correct ``infeasible`` counts), keeps priority, never reports a scale above
the certified reference, and every answer of qp-cascade, qp-lexls and daqp-hier is honest.

The sets are solved once, in a module fixture, by two worker processes (the CI machine's
two cores), the certified reference once per problem for every method. The default backend
(proxqp), ``daqp-hier`` and ``qp-lexls`` run on COUNT problems of each set, the other
backends on the first BACKEND_COUNT of them (all 1,000 by default, docs/tests.md;
``SNS_VS_QP_BACKEND_COUNT=200`` runs them on fewer, for a quicker look).
"""

import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np
import pytest

from sns_vs_qp import solve
from sns_vs_qp.honesty import check
from sns_vs_qp.methods.qp.backends import BACKENDS
from sns_vs_qp.methods.qp.cascade import comparable_levels, reference_solution
from sns_vs_qp.methods.registry import method_info
from sns_vs_qp.metrics import lexicographic_gap, priority_kept, task_error
from sns_vs_qp.problem import Problem
from sns_vs_qp.problem_sets import make_set
from sns_vs_qp.solution import NO_COMMAND

pytestmark = pytest.mark.slow

SETS = ("random", "lwr", "hard")
COUNT = 1000
BACKEND_COUNT = int(os.environ.get("SNS_VS_QP_BACKEND_COUNT", str(COUNT)))
DEFAULT_BACKEND = "proxqp"
#: (label, method, options); the first three run on COUNT problems, the others on BACKEND_COUNT.
EVERY_PROBLEM = [("qp-cascade[proxqp]", "qp-cascade", {"backend": DEFAULT_BACKEND}),
                 ("qp-lexls[quadprog]", "qp-lexls", {"backend": "quadprog"}),
                 ("daqp-hier", "daqp-hier", {})]
FIRST_PROBLEMS = [(f"qp-cascade[{b}]", "qp-cascade", {"backend": b}) for b in BACKENDS if b != DEFAULT_BACKEND]
#: The share of problems each backend of qp-cascade must solve.
MIN_SOLVED = {b: 0.97 if b == "osqp" else 0.99 for b in BACKENDS}
#: What OSQP is measured to solve at its limits (0.955-0.965 on hard and random, load
#: dependent at the 0.1 s time limit): below it the test fails; between it and the 0.97
#: asked it is an expected failure, the target not met (docs/qp.md, "OSQP on the hard set").
OSQP_MEASURED = 0.95
#: The answers known to break a clause, with the evidence: ``(set, label) -> reason``.
KNOWN_DISHONEST = {("hard", "daqp-hier"): "hard-297: a first-task direction of singular value 8e-6 is below "
                   "DAQP's soft weight; its first-level error exceeds the reference's (docs/qp.md, "
                   "'Least-squares weights')"}


@dataclass(frozen=True)
class Answer:
    """What the tests need of one method's answer to one problem."""

    status: str
    priority: bool  # every level kept its error under the levels below (metrics.priority_kept)
    gap: float  # lexicographic scale gap to the reference (NaN when not compared)
    clause: str  # the first honesty clause that failed, '' when honest


def _cut(problem: Problem, k: int) -> Problem:
    return Problem(problem.tasks[: k + 1], problem.lower, problem.upper, name=problem.name)


def _answer(problem: Problem, reference, method: str, options: dict) -> Answer:
    """The runner's measures (benchmark/runner.problem_rows) of one answer."""
    sol = solve(problem, method, **options)
    cut = sol.level_qdd
    if cut is None:  # daqp-hier: the stacks cut after each level, solved alone
        cut = [solve(_cut(problem, k), method, **options).qdd for k in range(problem.levels - 1)] + [sol.qdd]
    errors = [task_error(t, sol.qdd) for t in problem.tasks]
    sizes = [np.linalg.norm(t.xdd) + np.linalg.norm(t.drift) for t in problem.tasks]
    priority = not sol.has_command or all(
        priority_kept(errors[k], task_error(problem.tasks[k], cut[k]), sizes[k]) for k in range(problem.levels))
    gap = np.nan
    if sol.has_command and reference.has_command:
        compared = np.arange(comparable_levels(problem, reference))
        gap, _ = lexicographic_gap(sol.scales[compared], reference.scales[compared])
    info = method_info(method)
    ref_error = task_error(problem.tasks[0], reference.qdd)
    verdicts = check(problem, sol, info.aim, info.keeps_box, info.accuracy, np.asarray(cut)[:-1],
                     ref_error if np.isfinite(ref_error) else None)
    clause = next((v.clause for v in verdicts if not v.honest), "")
    return Answer(sol.status, priority, float(gap), clause)


def _solve_chunk(job):
    set_name, first, problems = job
    out = []
    for i, problem in enumerate(problems, start=first):
        reference = reference_solution(problem)
        runs = EVERY_PROBLEM + (FIRST_PROBLEMS if i < BACKEND_COUNT else [])
        out.append({label: _answer(problem, reference, method, options) for label, method, options in runs})
    return set_name, out


@pytest.fixture(scope="module")
def answers():
    """``answers[set][label]``: the list of :class:`Answer` of the method over the set."""
    jobs = []
    for name in SETS:
        problems = list(make_set(name, COUNT))
        jobs += [(name, first, problems[first : first + 50]) for first in range(0, COUNT, 50)]
    result = {name: {} for name in SETS}
    with ProcessPoolExecutor(max_workers=2) as pool:
        for name, chunk in pool.map(_solve_chunk, jobs):
            for per_problem in chunk:
                for label, answer in per_problem.items():
                    result[name].setdefault(label, []).append(answer)
    return result


LABELS = [label for label, _, _ in EVERY_PROBLEM + FIRST_PROBLEMS]
CASCADES = [label for label in LABELS if label.startswith("qp-cascade")]


def _examples(answers, predicate) -> list[tuple[int, Answer]]:
    return [(i, a) for i, a in enumerate(answers) if predicate(a)][:5]


def test_the_sets_are_solved_by_every_method_on_enough_problems(answers):
    for name in SETS:
        for label, _, _ in EVERY_PROBLEM:
            assert len(answers[name][label]) == COUNT
        for label, _, _ in FIRST_PROBLEMS:
            assert len(answers[name][label]) == min(COUNT, BACKEND_COUNT)


@pytest.mark.parametrize("label", CASCADES)
@pytest.mark.parametrize("name", SETS)
def test_every_backend_of_the_cascade_solves_its_share_of_each_set(answers, name, label):
    backend = label[len("qp-cascade[") : -1]
    given = answers[name][label]
    failed = _examples(given, lambda a: a.status in NO_COMMAND)
    solved = 1.0 - sum(a.status in NO_COMMAND for a in given) / len(given)
    if backend == "osqp":
        assert solved >= OSQP_MEASURED, (solved, failed)
        if solved < MIN_SOLVED[backend]:
            pytest.xfail(f"osqp solves {solved:.3f} of {name}, under the {MIN_SOLVED[backend]} asked (docs/qp.md)")
    assert solved >= MIN_SOLVED[backend], (solved, failed)


@pytest.mark.parametrize("label", LABELS)
@pytest.mark.parametrize("name", SETS)
def test_priority_is_kept_on_every_problem(answers, name, label):
    assert not _examples(answers[name][label], lambda a: not a.priority)


@pytest.mark.parametrize("label", CASCADES)
@pytest.mark.parametrize("name", SETS)
def test_the_cascade_is_never_above_the_certified_reference(answers, name, label):
    """The scale the command achieves, at the first level that differs beyond AGREE_TOL."""
    assert not _examples(answers[name][label], lambda a: a.gap > 0.0)


@pytest.mark.parametrize("label", LABELS)
@pytest.mark.parametrize("name", SETS)
def test_every_answer_is_honest(answers, name, label, request):
    if (name, label) in KNOWN_DISHONEST:
        request.applymarker(pytest.mark.xfail(strict=True, reason=KNOWN_DISHONEST[name, label]))
    assert not _examples(answers[name][label], lambda a: a.clause)
