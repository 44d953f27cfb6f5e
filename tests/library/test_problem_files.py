"""The problem files of problems/ are what the package makes: the example of Sect. III bit for
bit, and each set file the set its first line's generator parameters give: the same problems,
names and metadata, their numbers to EXACT_RTOL (the generators multiply matrices, whose last
bits depend on the BLAS kernel; docs/tests.md, *Round-off*)."""

import numpy as np
import pytest
from helpers import PAPER_4R_FILE, PROBLEMS

from sns_vs_qp import load_problem, solve
from sns_vs_qp.problem_sets import load_set, make_set, paper_4r_problem
from sns_vs_qp.problem_sets.paper_4r import PAPER_4R_ANSWERS
from sns_vs_qp.tolerances import EXACT_RTOL

SET_FILES = sorted(PROBLEMS.glob("*.jsonl"))


def test_the_paper_4r_file_is_the_example_of_sect_iii():
    problem = load_problem(PAPER_4R_FILE)
    assert problem.to_dict() == paper_4r_problem().to_dict()
    qdd, scales = PAPER_4R_ANSWERS["sns"]
    sol = solve(problem, "sns")
    assert sol.qdd.tolist() == pytest.approx(qdd.tolist(), abs=1e-9) and sol.scales.tolist() == scales.tolist()


def test_there_is_a_file_of_each_kind_of_set():
    kinds = {load_set(path).generator["generator"] for path in SET_FILES}
    assert kinds == {"random", "lwr", "lwr-torque", "hard", "sweep", "robot"}
    assert {path.name for path in PROBLEMS.iterdir()} == {PAPER_4R_FILE.name, *(p.name for p in SET_FILES)}


@pytest.mark.parametrize("path", SET_FILES, ids=[p.stem for p in SET_FILES])
def test_a_set_file_is_the_set_its_generator_makes(path):
    given = load_set(path)
    params = dict(given.generator)
    kind, count, seed = params.pop("generator"), params.pop("count"), params.pop("seed")
    if kind == "robot":
        params["set_name"] = given.name  # a named robot set (humanoid) names its problems
    made = make_set(kind, count, seed, **params)
    assert [(p.name, p.sizes, p.n, p.meta) for p in given] == [(p.name, p.sizes, p.n, p.meta) for p in made]
    for file_problem, problem in zip(given, made):
        assert [t.name for t in file_problem.tasks] == [t.name for t in problem.tasks]
        pairs = [(file_problem.lower, problem.lower), (file_problem.upper, problem.upper)]
        pairs += [(a, b) for s, t in zip(file_problem.tasks, problem.tasks)
                  for a, b in ((s.J, t.J), (s.xdd, t.xdd), (s.drift, t.drift))]
        assert file_problem.rows == problem.rows
        pairs += [(getattr(file_problem, f), getattr(problem, f)) for f in ("G", "h", "inner_lower", "inner_upper")
                  if problem.rows]
        for ours, theirs in pairs:
            np.testing.assert_allclose(ours, theirs, rtol=0, atol=EXACT_RTOL * max(1.0, np.abs(theirs).max()),
                                       err_msg=f"{path.name}: {problem.name}")
