"""The rows ``G qdd <= h`` and the inner box of the problem format (docs/library.md):
validation naming the field, files bit for bit (version 2, version 1 still read), and the
methods that take only a box solving the inner box."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sns_vs_qp import Problem, Solution, Task, solve
from sns_vs_qp.errors import MethodError, ProblemError
from sns_vs_qp.honesty import check
from sns_vs_qp.methods import registry
from sns_vs_qp.metrics import bound_violation
from sns_vs_qp.problem import load_problem, save_problem
from sns_vs_qp.problem_sets import make_set
from sns_vs_qp.problem_sets.io import ProblemSet, load_set, save_set


def with_rows(problem: Problem, rng: np.random.Generator, rows: int = 4) -> Problem:
    """``problem`` with random rows and an inner box, half the box, inside them by a margin."""
    G = rng.standard_normal((rows, problem.n))
    middle, half = (problem.lower + problem.upper) / 2, (problem.upper - problem.lower) / 4
    inner_lower, inner_upper = middle - half, middle + half
    worst = np.maximum(G * inner_lower, G * inner_upper).sum(axis=1)
    h = worst + rng.uniform(0.0, 1.0, rows) * np.abs(worst).max()
    return Problem(problem.tasks, problem.lower, problem.upper, problem.name, problem.meta,
                   G=G, h=h, inner_lower=inner_lower, inner_upper=inner_upper)


def same_bits(a: np.ndarray | None, b: np.ndarray | None) -> bool:
    return (a is None and b is None) or (a is not None and b is not None and a.dtype == b.dtype
                                         and a.shape == b.shape and a.tobytes() == b.tobytes())


@pytest.fixture(scope="module")
def problems_with_rows() -> list[Problem]:
    rng = np.random.default_rng(5)
    return [with_rows(p, rng) for kind in ("random", "lwr") for p in make_set(kind, 100, 5)]


def test_problems_with_rows_round_trip_through_their_files_bit_for_bit(problems_with_rows, tmp_path):
    save_set(ProblemSet("rows", problems_with_rows), tmp_path / "rows.jsonl")
    loaded = load_set(tmp_path / "rows.jsonl")
    for problem, again in zip(problems_with_rows, loaded, strict=True):
        save_problem(problem, tmp_path / "one.json")
        for copy in (again, load_problem(tmp_path / "one.json")):
            for name in ("lower", "upper", "G", "h", "inner_lower", "inner_upper"):
                assert same_bits(getattr(problem, name), getattr(copy, name)), (problem.name, name)
            assert copy.rows == problem.rows == 4
    assert json.loads((tmp_path / "one.json").read_text())["version"] == 2


def test_a_version_1_file_still_reads_and_cannot_hold_rows(problems_with_rows, tmp_path):
    plain = make_set("random", 1, 3)[0].to_dict()
    plain["version"] = 1
    again = Problem.from_dict(plain)
    assert again.G is None and again.rows == 0
    data = problems_with_rows[0].to_dict()
    data["version"] = 1
    with pytest.raises(ProblemError, match="field 'G' needs version 2"):
        Problem.from_dict(data, where="old.json")


BOX = (-np.ones(3), np.ones(3))
TASK = Task(np.ones((1, 3)), [1.0])
INNER = {"inner_lower": -0.5 * np.ones(3), "inner_upper": 0.5 * np.ones(3)}
MALFORMED = [
    ({"G": np.eye(3)}, "G: given without h"),
    ({"h": np.ones(3)}, "h: given without G"),
    ({"G": np.eye(3), "h": np.ones(3), "inner_lower": np.zeros(3)}, "inner_lower: given without inner_upper"),
    ({**INNER}, "inner_lower: an inner box is the box inside the rows"),
    ({"G": np.eye(2), "h": np.ones(2)}, r"G: shape \(2, 2\), expected \(r, 3\)"),
    ({"G": np.zeros((0, 3)), "h": np.ones(0)}, r"G: shape \(0, 3\)"),
    ({"G": np.eye(3), "h": np.ones(2)}, r"h: shape \(2,\) does not match G's 3 rows"),
    ({"G": np.eye(3), "h": [1.0, np.nan, 1.0]}, r"h\[1\]: value nan is not finite"),
    ({"G": [[1.0, 0.0, np.inf]], "h": [1.0]}, "G.*not finite"),
    ({"G": [[1.0, 0.0, 2e12]], "h": [1.0]}, "G.*1e12"),
    ({"G": np.eye(3), "h": np.ones(3), "inner_lower": np.zeros(2), "inner_upper": np.zeros(2)},
     r"inner_lower: shape \(2,\)"),
    ({"G": np.eye(3), "h": np.ones(3), "inner_lower": [-2.0, 0.0, 0.0], "inner_upper": np.zeros(3)},
     r"inner_lower\[0\]: the inner box must lie in the box"),
    ({"G": np.eye(3), "h": np.ones(3), "inner_lower": np.zeros(3), "inner_upper": [0.0, 2.0, 0.0]},
     r"inner_upper\[1\]: the inner box must lie in the box"),
    ({"G": np.eye(3), "h": np.ones(3), "inner_lower": [0.0, 0.5, 0.0], "inner_upper": [0.0, 0.4, 0.0]},
     r"inner_upper\[1\]: the inner box must lie in the box"),
    ({"G": np.eye(3), "h": [1.0, 0.4, 1.0], **INNER}, r"leaves row 1 of G qdd <= h: max G\[1\] qdd over it is 0.5"),
]


@pytest.mark.parametrize(("rows", "message"), MALFORMED)
def test_malformed_rows_and_inner_boxes_are_problem_errors_naming_the_field(rows, message):
    with pytest.raises(ProblemError, match=message):
        Problem([TASK], *BOX, **rows)


def test_the_inner_box_is_checked_against_the_rows_exactly():
    """``0.1 + 0.2`` of doubles is 0.3000000000000000166...: in floats 0.30000000000000004, so
    h = 0.3 (0.2999999999999999888...) is left and h = 0.30000000000000004 is met; and
    ``1 + 2^-53`` rounds to 1 in floats while the exact sum leaves h = 1."""
    inner = {"inner_lower": np.zeros(3), "inner_upper": np.ones(3)}
    Problem([TASK], *BOX, G=[[0.1, 0.2, 0.0]], h=[0.30000000000000004], **inner)
    with pytest.raises(ProblemError, match="leaves row 0"):
        Problem([TASK], *BOX, G=[[0.1, 0.2, 0.0]], h=[0.3], **inner)
    Problem([TASK], *BOX, G=[[1.0, 2.0**-53, 0.0]], h=[1.0 + 2.0**-52], **inner)
    with pytest.raises(ProblemError, match="leaves row 0"):
        Problem([TASK], *BOX, G=[[1.0, 2.0**-53, 0.0]], h=[1.0], **inner)


def test_a_box_only_method_solves_the_inner_box(problems_with_rows):
    for problem in problems_with_rows[:50]:
        inner = Problem(problem.tasks, problem.inner_lower, problem.inner_upper, problem.name)
        assert problem.inner_problem() is problem.inner_problem()  # made once
        for method in ("sns", "sns-fast"):
            got, alone = solve(problem, method), solve(inner, method)
            assert got.extras["box"] == "inner"
            assert got.status == alone.status and same_bits(got.qdd, alone.qdd), (problem.name, method)
            assert np.all(problem.G @ got.qdd <= problem.h + 1e-9 * (1.0 + np.abs(problem.h)))


def test_a_problem_with_rows_and_no_inner_box_is_a_method_error_for_a_box_only_method():
    problem = Problem([TASK], *BOX, name="torque", G=np.eye(3), h=np.ones(3))
    with pytest.raises(MethodError, match="method 'sns' takes only a box: problem 'torque' has rows"):
        solve(problem, "sns")
    with pytest.raises(ProblemError, match="no inner box"):
        problem.inner_problem()


def test_a_method_that_takes_rows_receives_them(monkeypatch):
    seen = []

    def rows_method(problem):
        seen.append(problem)
        return registry._REGISTRY["sns"].func(problem.inner_problem())

    info = registry.MethodInfo("rows", rows_method, "direction", True, 1e-9, None, takes_rows=True)
    monkeypatch.setitem(registry._REGISTRY, "rows", info)
    problem = Problem([TASK], *BOX, G=np.eye(3), h=np.ones(3), **INNER)
    assert "box" not in solve(problem, "rows").extras
    assert seen[0] is problem and seen[0].rows == 3


def test_the_honesty_check_and_the_box_violation_include_the_rows():
    problem = Problem([TASK], *BOX, G=[[1.0, 1.0, 0.0]], h=[1.0], **INNER)
    inside = Solution(qdd=np.array([0.5, 0.5, 0.0]), scales=np.array([0.5]), status="scaled", method="m",
                      solve_time=0.0)
    outside = Solution(qdd=np.array([0.75, 0.75, 0.0]), scales=np.array([1.0]), status="optimal", method="m",
                       solve_time=0.0)
    assert [v.clause for v in check(problem, inside, "none", True, 1e-9)] == [""]
    verdict = check(problem, outside, "none", True, 1e-9)[0]
    assert (verdict.clause, verdict.value, verdict.bound) == ("rows", 0.5, pytest.approx(2e-9))
    assert check(problem, outside, "none", False, 1e-9)[0].honest  # a method that does not keep the box
    assert bound_violation(problem, outside.qdd) == pytest.approx(0.25)
    assert bound_violation(problem, inside.qdd) == 0.0


def test_the_runner_records_which_box_a_method_solved(problems_with_rows, tmp_path):
    from sns_vs_qp.benchmark.runner import run_benchmark
    from sns_vs_qp.benchmark.specs import MethodSpec

    frame = run_benchmark([ProblemSet("rows", problems_with_rows[:5])], [MethodSpec("sns", "sns")], tmp_path,
                          repeats=1, progress=False)
    assert set(frame["box"]) == {"inner"} and frame["honest"].all()
    assert (frame["box_violation"] <= 0.0).all()


def test_each_method_is_held_against_the_reference_on_the_problem_it_solved(problems_with_rows, tmp_path):
    from sns_vs_qp.benchmark.runner import run_benchmark
    from sns_vs_qp.benchmark.specs import REFERENCE, MethodSpec

    problems = problems_with_rows[:6]
    frame = run_benchmark([ProblemSet("rows", problems)], [MethodSpec("sns", "sns"),
                          MethodSpec("qp-cascade[quadprog]", "qp-cascade", {"backend": "quadprog"})], tmp_path,
                          repeats=1, progress=False)
    for i, problem in enumerate(problems):
        on_rows, on_inner = REFERENCE(problem), REFERENCE(problem.inner_problem())
        rows = frame[frame["problem_id"] == i]
        for method, reference, box in (("sns", on_inner, "inner"), ("qp-cascade[quadprog]", on_rows, "box")):
            mine = rows[rows["method"] == method].sort_values("level")
            assert set(mine["box"]) == {box}
            np.testing.assert_allclose(mine["reference_scale"], reference.scales, atol=1e-9)
    assert frame.loc[frame["method"] == "sns", "agree"].mean() >= 0.5
