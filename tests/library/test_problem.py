"""The data shape: validation, files, errors that name the field and the value."""

import dataclasses
import json

import numpy as np
import pytest
from helpers import PAPER_4R_FILE, paper_4r_data

from sns_vs_qp import MethodError, Problem, ProblemError, Task, load_problem, method_names, save_problem, solve
from sns_vs_qp.problem_sets.io import load_set, save_set
from sns_vs_qp.problem_sets.random import random_set


def test_the_package_exports_its_top_level_names():
    import sns_vs_qp

    for name in ("Task", "Problem", "Solution", "ProblemError", "MethodError", "solve", "methods",
                 "load_problem", "save_problem", "JointLimits", "shape_bounds"):
        assert hasattr(sns_vs_qp, name), name
    assert {"sns", "tp-clip", "tp-scaled"} <= set(method_names())


def test_configuration_space_task_is_identity():
    assert Task(J=np.eye(3), xdd=np.ones(3)).is_configuration_space
    assert not Task(J=np.eye(3)[:2], xdd=np.ones(2)).is_configuration_space
    assert not Task(J=2 * np.eye(3), xdd=np.ones(3)).is_configuration_space


def test_the_derived_attributes_are_declared_fields():
    task = Task(J=np.eye(3), xdd=np.ones(3))
    problem = Problem((task, Task(J=np.ones((1, 3)), xdd=[1.0])), -np.ones(3), np.ones(3))
    assert [f.name for f in dataclasses.fields(Task)] == ["J", "xdd", "drift", "name", "is_configuration_space"]
    assert [f.name for f in dataclasses.fields(Problem)] == ["tasks", "lower", "upper", "name", "meta", "G", "h",
                                                             "inner_lower", "inner_upper", "sizes"]
    assert problem.sizes == (3, 1)
    assert dataclasses.replace(problem, name="renamed").sizes == (3, 1)
    rows = dataclasses.replace(problem, G=np.eye(3), h=np.ones(3), inner_lower=np.zeros(3), inner_upper=np.zeros(3))
    assert rows.rows == 3 and rows.sizes == (3, 1) and dataclasses.replace(rows, name="again").rows == 3


def test_drift_defaults_to_zero():
    t = Task(J=np.ones((2, 3)), xdd=np.ones(2))
    assert np.array_equal(t.drift, np.zeros(2))


def test_a_loaded_problems_arrays_are_read_only():
    p = load_problem(PAPER_4R_FILE)
    with pytest.raises(ValueError):
        p.lower[0] = 5.0


def test_file_round_trip_bit_for_bit(tmp_path):
    for p in random_set(count=50, seed=7):
        path = tmp_path / "p.json"
        save_problem(p, path)
        q = load_problem(path)
        assert q.name == p.name and q.meta == p.meta
        assert q.lower.tobytes() == p.lower.tobytes() and q.upper.tobytes() == p.upper.tobytes()
        for a, b in zip(p.tasks, q.tasks):
            for f in ("J", "xdd", "drift"):
                assert getattr(a, f).tobytes() == getattr(b, f).tobytes()


def test_set_round_trip_bit_for_bit(tmp_path):
    s = random_set(count=30, seed=3)
    save_set(s, tmp_path / "s.jsonl")
    t = load_set(tmp_path / "s.jsonl")
    assert t.generator == s.generator and len(t) == 30
    for p, q in zip(s, t):
        assert json.dumps(p.to_dict()) == json.dumps(q.to_dict())


def _task(**kw):
    args = {"J": np.ones((1, 3)), "xdd": np.ones(1)}
    args.update(kw)
    return Task(**args)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"J": [[1.0, np.nan, 0.0]]}, ["J", "nan"]),
        ({"xdd": [np.inf]}, ["xdd", "inf"]),
        ({"drift": [np.nan]}, ["drift", "nan"]),
        ({"xdd": [1.0, 2.0]}, ["xdd", "(2,)"]),
        ({"drift": [1.0, 2.0]}, ["drift", "(2,)"]),
        ({"J": [1.0, 2.0, 3.0]}, ["J", "2-d"]),
        ({"J": [["a", 1, 2]]}, ["J[0, 0]", "'a' is a string"]),
    ],
)
def test_a_bad_task_is_a_problem_error_naming_the_field(kwargs, words):
    with pytest.raises(ProblemError) as err:
        _task(**kwargs)
    for w in words:
        assert w in str(err.value)


def test_a_bad_problem_is_a_problem_error_naming_the_field():
    t = _task()
    with pytest.raises(ProblemError, match="empty"):
        Problem(tasks=(), lower=-np.ones(3), upper=np.ones(3))
    with pytest.raises(ProblemError, match=r"lower\[1\] = 2.0 > upper\[1\] = 1.0"):
        Problem(tasks=(t,), lower=[-1, 2, -1], upper=[1, 1, 1])
    with pytest.raises(ProblemError, match=r"upper: shape \(2,\)"):
        Problem(tasks=(t,), lower=-np.ones(3), upper=np.ones(2))
    with pytest.raises(ProblemError, match="4 columns, but the box has n = 3"):
        Problem(tasks=(Task(J=np.ones((1, 4)), xdd=[1.0]),), lower=-np.ones(3), upper=np.ones(3))
    with pytest.raises(ProblemError, match="m = 4 rows exceed n = 3"):
        Problem(tasks=(Task(J=np.ones((4, 3)), xdd=np.ones(4)),), lower=-np.ones(3), upper=np.ones(3))
    with pytest.raises(ProblemError, match=r"upper\[0\]: value inf is not finite"):
        Problem(tasks=(t,), lower=-np.ones(3), upper=[np.inf, 1, 1])
    with pytest.raises(ProblemError, match=r"tasks\[0\]: expected a Task"):
        Problem(tasks=("x",), lower=-np.ones(3), upper=np.ones(3))


def test_an_unknown_method_or_option_is_a_method_error(paper_4r):
    p = paper_4r
    with pytest.raises(MethodError, match="unknown method 'nope'.*sns"):
        solve(p, "nope")
    with pytest.raises(MethodError, match="method 'sns' has no option 'foo'"):
        solve(p, "sns", foo=1)


def test_file_errors_name_the_file_and_the_field(tmp_path):
    with pytest.raises(ProblemError, match="missing.json: no such file"):
        load_problem(tmp_path / "missing.json")
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(ProblemError, match="bad.json: not JSON"):
        load_problem(tmp_path / "bad.json")
    data = paper_4r_data()
    for field in ("lower", "upper", "tasks"):
        broken = {k: v for k, v in data.items() if k != field}
        (tmp_path / "f.json").write_text(json.dumps(broken))
        with pytest.raises(ProblemError, match=f"f.json: missing field '{field}'"):
            load_problem(tmp_path / "f.json")
    broken = paper_4r_data()
    del broken["tasks"][1]["xdd"]
    (tmp_path / "g.json").write_text(json.dumps(broken))
    with pytest.raises(ProblemError, match=r"g.json: tasks\[1\]: missing field 'xdd'"):
        load_problem(tmp_path / "g.json")
    broken = paper_4r_data()
    broken["tasks"][0]["J"][1][2] = "x"
    (tmp_path / "h.json").write_text(json.dumps(broken))
    with pytest.raises(ProblemError, match=r"h.json: tasks\[0\]: .*J\[1, 2\]: 'x' is a string, expected a number"):
        load_problem(tmp_path / "h.json")
    (tmp_path / "v.json").write_text(json.dumps({**data, "version": 9}))
    with pytest.raises(ProblemError, match="'version' is 9"):
        load_problem(tmp_path / "v.json")
    (tmp_path / "w.json").write_text(json.dumps({**data, "format": "other"}))
    with pytest.raises(ProblemError, match="'format' is 'other'"):
        load_problem(tmp_path / "w.json")


def test_set_errors_name_file_and_line(tmp_path):
    s = random_set(count=3, seed=1)
    path = tmp_path / "s.jsonl"
    save_set(s, path)
    lines = path.read_text().splitlines()
    record = json.loads(lines[2])
    record["lower"][0] = 1e9
    (tmp_path / "t.jsonl").write_text("\n".join([lines[0], lines[1], json.dumps(record), lines[3]]) + "\n")
    with pytest.raises(ProblemError, match=r"t.jsonl:3: lower\[0\] = 1000000000.0 > upper"):
        load_set(tmp_path / "t.jsonl")
    (tmp_path / "u.jsonl").write_text("\n".join([lines[0], lines[1], "oops"]) + "\n")
    with pytest.raises(ProblemError, match="u.jsonl:3: not JSON"):
        load_set(tmp_path / "u.jsonl")
    (tmp_path / "c.jsonl").write_text("\n".join(lines[:3]) + "\n")
    with pytest.raises(ProblemError, match="count = 3, file holds 2"):
        load_set(tmp_path / "c.jsonl")
    (tmp_path / "e.jsonl").write_text(lines[1] + "\n")  # a problem where the header should be
    with pytest.raises(ProblemError, match="header field 'format'"):
        load_set(tmp_path / "e.jsonl")


def test_the_objects_own_read_only_copies():
    J, xdd, drift = np.arange(6.0).reshape(2, 3), np.ones(2), np.full(2, 0.5)
    lower, upper = -np.ones(3), np.ones(3)
    task = Task(J=J, xdd=xdd, drift=drift, name="t")
    problem = Problem(tasks=[task], lower=lower, upper=upper, name="p", meta={"a": 1})
    owned = {"J": (task.J, J), "xdd": (task.xdd, xdd), "drift": (task.drift, drift),
             "lower": (problem.lower, lower), "upper": (problem.upper, upper)}
    for name, (kept, given) in owned.items():
        assert kept is not given and not np.shares_memory(kept, given), name
        assert kept.dtype == np.float64 and kept.tobytes() == given.tobytes(), name
        with pytest.raises(ValueError):
            kept[0] = 1.0  # read-only
        given[0] = 7.0  # the caller's arrays stay the caller's
        assert np.all(kept[0] != 7.0), name
    assert problem.tasks == (task,) and problem.name == "p" and problem.meta == {"a": 1}
    assert Task(J=np.ones((1, 2)), xdd=[1.0]).drift.flags.writeable is False


@pytest.mark.parametrize("J, bad", [
    (np.array([[1e12, -1e12, 1e12]]), None),  # the cheap test (the norm) fails: each entry is looked at
    (np.array([[1.0, -np.inf, np.inf]]), r"\[0, 1\]: value -inf is not finite"),
    (np.array([[1.0, 0.0, np.nextafter(-1e12, -np.inf)]]), r"\[0, 2\]: value -1000000000000.0001 exceeds the limit"),
    (np.array([[1.7e308, 1.7e308, 0.0]]), r"\[0, 0\]: value 1.7e\+308 exceeds the limit \|value\| <= 1e12"),
    (np.array([[1.0, 2.0, 3.0]], dtype=np.float32), None),
    (np.array([[1, 2, 3]]), None),  # integers become floats
    (np.asfortranarray(np.arange(6.0).reshape(2, 3))[:1], None),  # any memory layout
])
def test_values_are_checked_entry_by_entry_when_the_norm_is_large(J, bad):
    if bad is None:
        task = Task(J=J, xdd=[1.0])
        assert task.J.dtype == np.float64 and np.array_equal(task.J, J)
    else:
        with pytest.raises(ProblemError, match=r"task.J" + bad):
            Task(J=J, xdd=[1.0])


def test_errors_name_the_task():
    with pytest.raises(ProblemError, match=r"task 'ee'.xdd: shape \(2,\) does not match J's 1 rows"):
        Task(J=np.ones((1, 3)), xdd=np.ones(2), name="ee")
    with pytest.raises(ProblemError, match=r"task 'ee'.drift\[0\]: value nan is not finite"):
        Task(J=np.ones((1, 3)), xdd=np.ones(1), drift=[np.nan], name="ee")
    with pytest.raises(ProblemError, match=r"task.J: empty matrix of shape \(0, 3\)"):
        Task(J=np.ones((0, 3)), xdd=np.ones(0))
    with pytest.raises(ProblemError, match=r"tasks\[0\] \(ee\).J: 3 columns, but the box has n = 2"):
        Problem(tasks=(Task(J=np.ones((1, 3)), xdd=[1.0], name="ee"),), lower=-np.ones(2), upper=np.ones(2))

