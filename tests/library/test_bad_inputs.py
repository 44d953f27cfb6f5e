"""A catalogue of malformed inputs to the library's API: problems, tasks, files, problem sets,
joint limits, ``shape_bounds``, ``solve`` and the methods' options.

Each case raises the package's error (ProblemError, MethodError; never a TypeError,
OverflowError, UnicodeDecodeError, ...) with a message of one line naming the field and the
value. The experiments' settings: tests/experiments/test_bad_settings.py; the command line:
tests/cli/test_command_line_errors.py.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers import PAPER_4R_FILE, assert_error_names
from helpers import paper_4r_data as _data
from helpers import paper_4r_task_data as _task_data

from sns_vs_qp import JointLimits, Problem, Task, load_problem, save_problem, shape_bounds, solve
from sns_vs_qp.errors import MethodError, ProblemError, RunFolderError, SnsVsQpError
from sns_vs_qp.problem_sets import load_set, make_set, save_set

PAPER = load_problem(PAPER_4R_FILE)
DATA = _data()
TASK = Task(J=np.ones((1, 3)), xdd=[1.0])
BOX = (-np.ones(3), np.ones(3))
LIMITS = {"q_min": [-1.0, -1.0], "q_max": [1.0, 1.0], "v_max": [1.0, 1.0], "a_min": [-1.0, -1.0], "a_max": [1.0, 1.0]}
LIMITS_2 = JointLimits(**LIMITS)
ZEROS_2 = np.zeros(2)


def _from_dict(data):
    return lambda: Problem.from_dict(data, where="p.json")


def _problem_file(tmp_path, text: str | bytes):
    path = tmp_path / "p.json"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return path


def _load_text(text: str | bytes):
    return lambda tmp_path: load_problem(_problem_file(tmp_path, text))


def _set_lines(tmp_path, lines: list[str]):
    path = tmp_path / "s.jsonl"
    path.write_text("".join(line + "\n" for line in lines))
    return path


def _set_text(change):
    """A set file of two random problems, its lines changed by ``change(lines)``, loaded."""
    def call(tmp_path):
        save_set(make_set("random", 2, 0), tmp_path / "s.jsonl")
        lines = (tmp_path / "s.jsonl").read_text().splitlines()
        return load_set(_set_lines(tmp_path, change(lines)))
    return call


def _header(**changes):
    def change(lines):
        header = json.loads(lines[0])
        header.update(changes)
        return [json.dumps(header), *lines[1:]]
    return change


NESTED = "[" * 100_000 + "]" * 100_000

# (id, call, error, words in the message). A call takes no argument, or tmp_path when it
# writes files (its name then starts with "file").
API_CASES = [
    # Task
    ("task J None", lambda: Task(J=None, xdd=[1.0]), ProblemError, ["task.J", "None"]),
    ("task J a string", lambda: Task(J="abc", xdd=[1.0]), ProblemError, ["task.J", "'abc'"]),
    ("task J 1-d", lambda: Task(J=[1.0, 2.0], xdd=[1.0]), ProblemError, ["task.J", "2-d"]),
    ("task J ragged", lambda: Task(J=[[1.0, 2.0], [3.0]], xdd=[1.0, 1.0]), ProblemError, ["task.J", "ragged"]),
    ("task J number as string", lambda: Task(J=[["1.5", 0, 0]], xdd=[1.0]), ProblemError, ["J[0, 0]", "'1.5'"]),
    ("task J bool", lambda: Task(J=[[True, 0, 0]], xdd=[1.0]), ProblemError, ["J[0, 0]", "True"]),
    ("task J complex list", lambda: Task(J=[[1 + 2j, 0, 0]], xdd=[1.0]), ProblemError, ["J[0, 0]", "complex"]),
    ("task J complex array", lambda: Task(J=np.ones((1, 3)) * 1j, xdd=[1.0]), ProblemError, ["task.J", "complex"]),
    ("task J bool array", lambda: Task(J=np.ones((1, 3), bool), xdd=[1.0]), ProblemError, ["task.J", "booleans"]),
    ("task J 10**400", lambda: Task(J=[[10**400, 0, 0]], xdd=[1.0]), ProblemError, ["J[0, 0]", "exceeds", "1e12"]),
    ("task J 1e300", lambda: Task(J=[[1e300, 0, 0]], xdd=[1.0]), ProblemError, ["J[0, 0]", "1e+300", "exceeds"]),
    ("task J nan", lambda: Task(J=[[0, np.nan, 0]], xdd=[1.0]), ProblemError, ["J[0, 1]", "nan", "not finite"]),
    ("task J None entry", lambda: Task(J=np.array([[1.0, None, 0]]), xdd=[1.0]), ProblemError, ["J[0, 1]", "None"]),
    ("task J empty", lambda: Task(J=np.ones((0, 3)), xdd=[]), ProblemError, ["task.J", "empty"]),
    ("task xdd 2-d", lambda: Task(J=np.ones((1, 3)), xdd=[[1.0]]), ProblemError, ["task.xdd", "1-d"]),
    ("task xdd length", lambda: Task(J=np.ones((1, 3)), xdd=[1.0, 2.0], name="ee"), ProblemError,
     ["task 'ee'.xdd", "(2,)"]),
    ("task drift a dict", lambda: Task(J=np.ones((1, 3)), xdd=[1.0], drift={"a": 1}), ProblemError, ["task.drift"]),
    ("task drift 1e13", lambda: Task(J=np.ones((1, 3)), xdd=[1.0], drift=[1e13]), ProblemError,
     ["task.drift[0]", "exceeds"]),
    ("task name not a string", lambda: Task(J=np.ones((1, 3)), xdd=[1.0], name=5), ProblemError,
     ["task.name", "5 (int)"]),
    # Problem
    ("problem tasks None", lambda: Problem(None, *BOX), ProblemError, ["tasks", "None"]),
    ("problem one Task not in a tuple", lambda: Problem(TASK, *BOX), ProblemError, ["tasks", "tasks=(task,)"]),
    ("problem tasks a string", lambda: Problem("ab", *BOX), ProblemError, ["tasks", "'ab'"]),
    ("problem tasks hold a non-Task", lambda: Problem((TASK, 3), *BOX), ProblemError, ["tasks[1]", "int"]),
    ("problem tasks empty", lambda: Problem((), *BOX), ProblemError, ["tasks", "empty"]),
    ("problem meta a list", lambda: Problem((TASK,), *BOX, meta=[1, 2]), ProblemError, ["meta", "[1, 2]"]),
    ("problem meta a string", lambda: Problem((TASK,), *BOX, meta="ab"), ProblemError, ["meta", "'ab'"]),
    ("problem name a list", lambda: Problem((TASK,), *BOX, name=["p"]), ProblemError, ["problem.name", "['p']"]),
    ("problem lower a dict", lambda: Problem((TASK,), {"a": 1}, BOX[1]), ProblemError, ["lower"]),
    ("problem upper shape", lambda: Problem((TASK,), BOX[0], np.ones(2)), ProblemError, ["upper", "(2,)"]),
    ("problem lower above upper", lambda: Problem((TASK,), [-1, 2, -1], np.ones(3)), ProblemError,
     ["lower[1] = 2.0 > upper[1] = 1.0"]),
    ("problem upper inf", lambda: Problem((TASK,), BOX[0], [np.inf, 1, 1]), ProblemError, ["upper[0]", "inf"]),
    ("problem lower -1e13", lambda: Problem((TASK,), [-1e13, -1, -1], BOX[1]), ProblemError,
     ["lower[0]", "-10000000000000.0", "exceeds"]),
    ("problem J columns", lambda: Problem((Task(J=np.ones((1, 4)), xdd=[1.0]),), *BOX), ProblemError,
     ["tasks[0].J", "4 columns"]),
    ("problem m > n", lambda: Problem((Task(J=np.ones((4, 3)), xdd=np.ones(4)),), *BOX), ProblemError,
     ["tasks[0].J", "m = 4"]),
    # the file format, through from_dict
    ("format drfit", _from_dict(_task_data(drfit=[1.0, 1.0])), ProblemError, ["tasks[0]", "'drfit'", "'drift'"]),
    ("format unknown field", _from_dict(_data(lowr=[0.0])), ProblemError, ["'lowr'", "'lower'"]),
    ("format version true", _from_dict(_data(version=True)), ProblemError, ["'version'", "True"]),
    ("format version 1.0", _from_dict(_data(version=1.0)), ProblemError, ["'version'", "1.0"]),
    ("format version a string", _from_dict(_data(version="1")), ProblemError, ["'version'", "'1'"]),
    ("format other format", _from_dict(_data(format="other")), ProblemError, ["'format'", "'other'"]),
    ("format tasks missing", _from_dict(_data(tasks=None)), ProblemError, ["missing field 'tasks'"]),
    ("format tasks an object", _from_dict(_data(tasks={})), ProblemError, ["'tasks'", "list"]),
    ("format task a number", _from_dict(_data(tasks=[3])), ProblemError, ["tasks[0]", "3 (int)"]),
    ("format J number as string", _from_dict(_task_data(J=[["1.5", 1, 1, 1], [0, 0, 0, 0]])), ProblemError,
     ["tasks[0]", "J[0, 0]", "'1.5'"]),
    ("format J bool", _from_dict(_task_data(J=[[True, 1, 1, 1], [0, 0, 0, 0]])), ProblemError,
     ["tasks[0]", "J[0, 0]", "True"]),
    ("format xdd null entry", _from_dict(_task_data(xdd=[None, 1.0])), ProblemError, ["xdd[0]", "None"]),
    ("format drift null", _from_dict(_task_data(drift=None)), ProblemError, ["tasks[0]", "'drift'", "null"]),
    ("format meta a list", _from_dict(_data(meta=[1])), ProblemError, ["'meta'", "[1]"]),
    ("format name a number", _from_dict(_data(name=3)), ProblemError, ["problem.name", "3 (int)"]),
    ("format lower holds a list", _from_dict(_data(lower=[[0.0]] * 4)), ProblemError, ["lower", "1-d"]),
    # files of one problem
    ("file J 10**400", _load_text(json.dumps(_task_data(J=[[10**400, 1, 1, 1], [0, 0, 0, 0]]))), ProblemError,
     ["p.json", "J[0, 0]", "exceeds"]),
    ("file J 1e400", _load_text(json.dumps(_task_data(J=[[1, 1, 1, 1], [0, 0, 0, 0]])).replace("[[1,", "[[1e400,")),
     ProblemError, ["p.json", "J[0, 0]", "inf", "not finite"]),
    ("file nested 100000 deep", _load_text(NESTED), ProblemError, ["p.json", "nested"]),
    ("file not UTF-8", _load_text(b"\xff\xfe{}"), ProblemError, ["p.json", "0xff", "UTF-8"]),
    ("file not JSON", _load_text("{not json"), ProblemError, ["p.json", "not JSON", "line 1"]),
    ("file empty", _load_text(""), ProblemError, ["p.json", "not JSON"]),
    ("file a JSON list", _load_text("[1, 2]"), ProblemError, ["p.json", "expected an object"]),
    ("file field twice", _load_text(json.dumps(_data()).replace('"name"', '"lower": [], "lower"', 1)), ProblemError,
     ["p.json", "'lower' appears twice"]),
    ("file missing", lambda tmp_path: load_problem(tmp_path / "none.json"), ProblemError,
     ["none.json", "no such file"]),
    ("file a folder", lambda tmp_path: load_problem(tmp_path), ProblemError, ["folder"]),
    ("file save into a missing folder", lambda tmp_path: save_problem(PAPER, tmp_path / "no" / "p.json"), ProblemError,
     ["p.json", "does not exist"]),
    ("file save meta not JSON", lambda tmp_path: save_problem(Problem((TASK,), *BOX, meta={"f": object()}),
                                                             tmp_path / "p.json"), ProblemError, ["meta", "JSON"]),
    # set files
    ("file set not UTF-8", lambda tmp_path: load_set(_problem_file(tmp_path, b"\x80abc")), ProblemError,
     ["0x80", "UTF-8"]),
    ("file set empty", lambda tmp_path: load_set(_problem_file(tmp_path, b"")), ProblemError, ["empty file"]),
    ("file set nested", lambda tmp_path: load_set(_problem_file(tmp_path, NESTED)), ProblemError, [":1:", "nested"]),
    ("file set header unknown field", _set_text(_header(drift=1)), ProblemError, [":1: header", "'drift'"]),
    ("file set header version true", _set_text(_header(version=True)), ProblemError, [":1:", "'version'", "True"]),
    ("file set header count a string", _set_text(_header(count="2")), ProblemError, [":1:", "'count'", "'2'"]),
    ("file set count differs", _set_text(_header(count=3)), ProblemError, ["count = 3", "2 problems"]),
    ("file set problem line not JSON", _set_text(lambda lines: [lines[0], lines[1], "oops"]), ProblemError,
     ["s.jsonl:3", "not JSON"]),
    ("file set problem with drfit", _set_text(lambda lines: [lines[0], lines[1].replace('"drift"', '"drfit"', 1),
                                                                lines[2]]), ProblemError, ["s.jsonl:2", "'drfit'"]),
    # JointLimits and shape_bounds
    ("limits from strings", lambda: JointLimits(**{**LIMITS, "q_min": ["a", "b"]}), ProblemError,
     ["JointLimits.q_min[0]", "'a'"]),
    ("limits ragged", lambda: JointLimits(**{**LIMITS, "v_max": [[1.0], [1.0, 2.0]]}), ProblemError,
     ["JointLimits.v_max", "1-d"]),
    ("limits a_max 0", lambda: JointLimits(**{**LIMITS, "a_max": [1.0, 0.0]}), ProblemError,
     ["JointLimits.a_max[1]", "positive"]),
    ("limits v_max 1e300", lambda: JointLimits(**{**LIMITS, "v_max": [1e300, 1.0]}), ProblemError,
     ["JointLimits.v_max[0]", "exceeds"]),
    ("limits q_min above q_max", lambda: JointLimits(**{**LIMITS, "q_min": [2.0, -1.0]}), ProblemError,
     ["JointLimits.q_min[0] = 2.0"]),
    ("bounds T a string", lambda: shape_bounds(ZEROS_2, ZEROS_2, LIMITS_2, "0.001"), ProblemError, ["T", "'0.001'"]),
    ("bounds T None", lambda: shape_bounds(ZEROS_2, ZEROS_2, LIMITS_2, None), ProblemError, ["T", "None"]),
    ("bounds T 1e300", lambda: shape_bounds(ZEROS_2, ZEROS_2, LIMITS_2, 1e300), ProblemError, ["T", "1e+300"]),
    ("bounds T 0", lambda: shape_bounds(ZEROS_2, ZEROS_2, LIMITS_2, 0.0), ProblemError, ["T", "positive", "0.0"]),
    ("bounds T nan", lambda: shape_bounds(ZEROS_2, ZEROS_2, LIMITS_2, float("nan")), ProblemError, ["T", "nan"]),
    ("bounds T 1e-300", lambda: shape_bounds(ZEROS_2, ZEROS_2, LIMITS_2, 1e-300), ProblemError, ["T", "1e-300"]),
    ("bounds limits a dict", lambda: shape_bounds(ZEROS_2, ZEROS_2, LIMITS, 1e-3), ProblemError,
     ["limits", "JointLimits", "dict"]),
    ("bounds q shape", lambda: shape_bounds(np.zeros(3), ZEROS_2, LIMITS_2, 1e-3), ProblemError, ["q", "(2,)"]),
    ("bounds qdot strings", lambda: shape_bounds(ZEROS_2, ["0", "0"], LIMITS_2, 1e-3), ProblemError,
     ["qdot[0]", "'0'"]),
    ("bounds q 1e13", lambda: shape_bounds(np.array([1e13, 0.0]), ZEROS_2, LIMITS_2, 1e-3), ProblemError,
     ["q[0]", "exceeds"]),
    ("bounds empty rule a string", lambda: shape_bounds(ZEROS_2, ZEROS_2, LIMITS_2, 1e-3, apply_empty_rule="no"),
     ProblemError, ["apply_empty_rule", "'no'"]),
    ("bounds a_min above a_max", lambda: shape_bounds(ZEROS_2, ZEROS_2, LIMITS_2, 1e-3, a_min=[2.0, 0.0],
                                                      a_max=[1.0, 1.0]), ProblemError, ["a_min[0] = 2.0"]),
    # solve and the methods' options
    ("solve method a list", lambda: solve(PAPER, ["sns"]), MethodError, ["method", "['sns']"]),
    ("solve method unknown", lambda: solve(PAPER, "snss"), MethodError, ["unknown method 'snss'"]),
    ("solve not a Problem", lambda: solve(DATA, "sns"), MethodError, ["Problem", "dict"]),
    ("solve unknown option", lambda: solve(PAPER, "sns", gain=1.0), MethodError, ["no option 'gain'"]),
    ("option backend a list", lambda: solve(PAPER, "qp-cascade", backend=["osqp"]), MethodError,
     ["'backend'", "['osqp']"]),
    ("option backend unknown", lambda: solve(PAPER, "qp-cascade", backend="osqpp"), MethodError, ["'osqpp'"]),
    ("option time_limit a string", lambda: solve(PAPER, "qp-cascade", time_limit="1"), MethodError,
     ["'time_limit'", "'1'"]),
    ("option time_limit inf", lambda: solve(PAPER, "daqp-hier", time_limit=float("inf")), MethodError,
     ["'time_limit'", "inf"]),
    ("option time_limit 1e300", lambda: solve(PAPER, "qp-lexls", time_limit=1e300), MethodError,
     ["'time_limit'", "1e+300", "exceeds"]),
    ("option time_limit True", lambda: solve(PAPER, "qp-cascade", time_limit=True), MethodError,
     ["'time_limit'", "True"]),
    ("option time_limit 0", lambda: solve(PAPER, "qp-cascade", time_limit=0.0), MethodError, ["time_limit", "0.0"]),
    ("option alpha a string", lambda: solve(PAPER, "qp-cascade", alpha="1"), MethodError, ["'alpha'", "'1'"]),
    ("option alpha negative", lambda: solve(PAPER, "qp-cascade", alpha=-1.0), MethodError, ["alpha", "-1.0"]),
    ("option of the former freezing", lambda: solve(PAPER, "qp-lexls", freeze="frozen"), MethodError,
     ["'freeze'", "no option", "backend, time_limit, warm_start"]),
    ("backend unknown", lambda: solve(PAPER, "qp-cascade", backend="nope"), MethodError, ["'nope'", "proxqp"]),
    ("option max_passes a string", lambda: solve(PAPER, "sns-optimal", max_passes="3"), MethodError,
     ["'max_passes'", "'3'"]),
    ("option max_passes a float", lambda: solve(PAPER, "sns-optimal", max_passes=2.5), MethodError,
     ["'max_passes'", "2.5"]),
    ("option optimal a string", lambda: solve(PAPER, "sns-fast", optimal="yes"), MethodError, ["'optimal'", "'yes'"]),
    ("option optimal a number", lambda: solve(PAPER, "sns-fast", optimal=1), MethodError, ["'optimal'", "1"]),
    ("option max_passes of sns-fast a string", lambda: solve(PAPER, "sns-fast", optimal=True, max_passes="3"),
     MethodError, ["'max_passes'", "'3'"]),
    ("option max_passes of sns-fast a float", lambda: solve(PAPER, "sns-fast", max_passes=2.5), MethodError,
     ["'max_passes'", "2.5"]),
    ("option max_passes of sns-fast 1e13", lambda: solve(PAPER, "sns-fast", max_passes=10**13), MethodError,
     ["'max_passes'", "exceeds"]),
    ("option exact no", lambda: solve(PAPER, "qp-cascade", exact="no"), MethodError, ["'exact'", "'no'"]),
    ("option warm_start not a Solution", lambda: solve(PAPER, "daqp-hier", warm_start=[0.0]), MethodError,
     ["'warm_start'", "Solution"]),
    # problem sets
    ("set unknown", lambda: make_set("lwr4"), ProblemError, ["unknown set 'lwr4'"]),
    ("set name a list", lambda: make_set(["lwr"]), ProblemError, ["set", "['lwr']"]),
    ("set count a string", lambda: make_set("random", "5"), ProblemError, ["'count'", "'5'"]),
    ("set count negative", lambda: make_set("random", -1), ProblemError, ["count", "-1"]),
    ("set seed negative", lambda: make_set("lwr", 2, -1), ProblemError, ["seed", "-1"]),
    ("set parameter a string", lambda: make_set("lwr", 2, speed="fast"), ProblemError, ["'speed'", "'fast'"]),
    ("set parameter nan", lambda: make_set("lwr", 2, k_d=float("nan")), ProblemError, ["'k_d'", "nan"]),
    ("set parameter unknown", lambda: make_set("hard", 2, boxes=1), ProblemError, ["unknown parameter 'boxes'"]),
    ("set n_max huge", lambda: make_set("random", 2, n_max=10**6), ProblemError, ["n_max", "1000000"]),
    ("set box width negative", lambda: make_set("random", 2, box_width_min=-1.0), ProblemError,
     ["box_width_min", "-1.0"]),
    ("set magnitudes strings", lambda: make_set("lwr", 2, magnitudes=["a"]), ProblemError, ["'magnitudes'", "'a'"]),
    ("set lwr T 1e300", lambda: make_set("lwr", 2, T=1e300), ProblemError, ["T", "1e+300"]),
    ("set paper-4r with a count", lambda: make_set("paper-4r", 3), ProblemError, ["paper-4r", "count"]),
]


@pytest.mark.parametrize("call, error, words", [pytest.param(c, e, w, id=i) for i, c, e, w in API_CASES])
def test_the_api_names_what_is_wrong_in_one_line(call, error, words, tmp_path):
    assert_error_names(call, error, words, tmp_path)


def test_every_package_error_is_a_sns_vs_qp_error_and_a_value_error():
    for error in (ProblemError, MethodError, RunFolderError):
        assert issubclass(error, SnsVsQpError) and issubclass(error, ValueError)
