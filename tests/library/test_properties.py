"""Property-based tests (hypothesis) of the file format and the library's constructors.

A valid problem round-trips bit for bit through ``to_dict``/``from_dict`` and through
``save_problem``/``load_problem`` (and a set through ``save_set``/``load_set``); random garbage
in any field of a problem, a file, the joint limits, ``shape_bounds``, the method options and
the generators' parameters is accepted or raises the package's error, one line, and nothing
else (the tests named ``..._raises_nothing_but_...``), so that the inputs no one listed are
tried too. The experiments' settings: tests/experiments/test_bad_settings.py.
"""

from __future__ import annotations

import json
import math
import tempfile
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest
from helpers import PAPER_4R_FILE, paper_4r_data
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from strategies import FAST, GARBAGE, GARBAGE_JSON, accepted_or_ours

from sns_vs_qp import JointLimits, Problem, Task, load_problem, save_problem, shape_bounds, solve
from sns_vs_qp.errors import MethodError, ProblemError
from sns_vs_qp.methods import method_names, method_options
from sns_vs_qp.problem_sets import GENERATORS, ProblemSet, load_set, make_set, save_set
from sns_vs_qp.tolerances import VALUE_LIMIT

#: Every finite float of the format (signed zeros and subnormals included).
FINITE = st.floats(min_value=-VALUE_LIMIT, max_value=VALUE_LIMIT, allow_nan=False)
JSON_SCALARS = st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=6)
JSON_VALUES = st.recursive(JSON_SCALARS, lambda inner: st.lists(inner, max_size=3)
                           | st.dictionaries(st.text(max_size=4), inner, max_size=3), max_leaves=6)


def _arrays(shape):
    return hnp.arrays(np.float64, shape, elements=FINITE)


@st.composite
def problems(draw) -> Problem:
    n = draw(st.integers(1, 6))
    tasks = []
    for _ in range(draw(st.integers(1, 3))):
        m = draw(st.integers(1, n))
        drift = draw(st.none() | _arrays(m))
        tasks.append(Task(J=draw(_arrays((m, n))), xdd=draw(_arrays(m)), drift=drift, name=draw(st.text(max_size=5))))
    a, b = draw(_arrays(n)), draw(_arrays(n))
    meta = draw(st.dictionaries(st.text(max_size=5), JSON_VALUES, max_size=3))
    return Problem(tuple(tasks), np.minimum(a, b), np.maximum(a, b), name=draw(st.text(max_size=5)), meta=meta)


def _same(p: Problem, q: Problem) -> None:
    assert (q.name, q.meta, q.sizes) == (p.name, p.meta, p.sizes)
    assert q.lower.tobytes() == p.lower.tobytes() and q.upper.tobytes() == p.upper.tobytes()
    for a, b in zip(p.tasks, q.tasks, strict=True):
        assert a.name == b.name and a.is_configuration_space == b.is_configuration_space
        for name in ("J", "xdd", "drift"):
            assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name


@FAST
@given(problems())
def test_a_valid_problem_round_trips_bit_for_bit(problem):
    _same(problem, Problem.from_dict(problem.to_dict()))
    _same(problem, Problem.from_dict(json.loads(json.dumps(problem.to_dict()))))
    with tempfile.TemporaryDirectory() as folder:
        save_problem(problem, Path(folder) / "p.json")
        _same(problem, load_problem(Path(folder) / "p.json"))
        save_set(ProblemSet("s", [problem, problem], {"generator": "test"}), Path(folder) / "s.jsonl")
        loaded = load_set(Path(folder) / "s.jsonl")
        assert loaded.name == "s" and loaded.generator == {"generator": "test"} and len(loaded) == 2
        for q in loaded:
            _same(problem, q)


PAPER = paper_4r_data()


def _paths(data, prefix=()):
    """Every place in the problem dict ``data`` where a value may be replaced: its fields, its
    tasks' fields, and each entry of each array."""
    if isinstance(data, dict):
        for key, value in data.items():
            yield (*prefix, key)
            yield from _paths(value, (*prefix, key))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            yield (*prefix, i)
            yield from _paths(value, (*prefix, i))


PAPER_PATHS = list(_paths(PAPER))


def _replaced(data, path, value):
    data = json.loads(json.dumps(data))
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return data


@FAST
@given(st.sampled_from(PAPER_PATHS), GARBAGE)
def test_garbage_in_any_field_of_a_problem_raises_nothing_but_problem_error(path, value):
    accepted_or_ours(lambda: Problem.from_dict(_replaced(PAPER, path, value)), ProblemError)


@FAST
@given(st.sampled_from(["", "tasks", "meta"]), st.text(min_size=1, max_size=8), GARBAGE_JSON)
def test_an_unknown_field_is_a_problem_error_and_a_known_or_meta_field_raises_nothing_else(where, key, value):
    data = json.loads(json.dumps(PAPER))
    target = data if where == "" else data["tasks"][0] if where == "tasks" else data["meta"]
    known = key in target
    target[key] = value
    if where == "meta" or known:
        accepted_or_ours(lambda: Problem.from_dict(data), ProblemError)  # meta is free-form
    else:
        with pytest.raises(ProblemError, match="unknown field"):
            Problem.from_dict(data)


@FAST
@given(st.binary(max_size=200) | st.text(max_size=200).map(str.encode))
def test_any_bytes_as_a_problem_or_set_file_raise_nothing_but_problem_error(data):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "f.json"
        path.write_bytes(data)
        accepted_or_ours(lambda: load_problem(path), ProblemError)
        accepted_or_ours(lambda: load_set(path), ProblemError)


@FAST
@given(st.data())
def test_a_mutated_problem_file_raises_nothing_but_problem_error(data):
    text = PAPER_4R_FILE.read_text()
    i = data.draw(st.integers(0, len(text) - 1))
    mutated = text[:i] + data.draw(st.text(max_size=3)) + text[i + data.draw(st.integers(0, 3)):]
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "p.json"
        path.write_text(mutated, encoding="utf-8", errors="surrogatepass")
        accepted_or_ours(lambda: load_problem(path), ProblemError)


TASK_ARGS = {"J": np.ones((2, 3)), "xdd": np.ones(2), "drift": np.zeros(2), "name": "t"}


@FAST
@given(st.sampled_from(list(TASK_ARGS)), GARBAGE)
def test_garbage_in_a_task_raises_nothing_but_problem_error(field, value):
    accepted_or_ours(lambda: Task(**{**TASK_ARGS, field: value}), ProblemError)


PROBLEM_ARGS = {"tasks": (Task(**TASK_ARGS),), "lower": -np.ones(3), "upper": np.ones(3), "name": "p", "meta": {}}


@FAST
@given(st.sampled_from(list(PROBLEM_ARGS)), GARBAGE | st.lists(GARBAGE, max_size=3))
def test_garbage_in_a_problem_raises_nothing_but_problem_error(field, value):
    accepted_or_ours(lambda: Problem(**{**PROBLEM_ARGS, field: value}), ProblemError)


LIMIT_ARGS = {"q_min": [-1.0, -2.0], "q_max": [1.0, 2.0], "v_max": [1.0, 3.0], "a_min": [-5.0, -5.0],
              "a_max": [5.0, 4.0]}
LIMITS = JointLimits(**LIMIT_ARGS)
BOUNDS_ARGS = {"q": np.zeros(2), "qdot": np.zeros(2), "limits": LIMITS, "T": 1e-3, "a_min": None, "a_max": None,
               "apply_empty_rule": True}


@FAST
@given(st.sampled_from(list(LIMIT_ARGS)), GARBAGE)
def test_garbage_in_joint_limits_raises_nothing_but_problem_error(field, value):
    accepted_or_ours(lambda: JointLimits(**{**LIMIT_ARGS, field: value}), ProblemError)


@FAST
@given(st.sampled_from(list(BOUNDS_ARGS)), GARBAGE)
def test_garbage_in_shape_bounds_raises_nothing_but_problem_error(field, value):
    accepted_or_ours(lambda: shape_bounds(**{**BOUNDS_ARGS, field: value}), ProblemError)


@FAST
@given(st.lists(FINITE, min_size=5, max_size=5), st.lists(FINITE, min_size=4, max_size=4),
       st.floats(min_value=1e-12, max_value=1e12))
def test_shape_bounds_at_any_size_within_the_limit_gives_a_box_or_a_problem_error(limits, state, T):
    """Limits, states and T anywhere within the package's limits: a box of finite numbers
    (``lower <= upper``) or a ProblemError, never an overflow or a division by zero."""
    q_lo, span, v_max, a_lo, a_hi = limits
    q_min, q_max = min(q_lo, q_lo + abs(span)), max(q_lo, q_lo + abs(span))
    box = accepted_or_ours(lambda: (JointLimits([q_min], [q_max], [abs(v_max)], [-abs(a_lo)], [abs(a_hi)]),),
                            ProblemError)
    if box is None:
        return
    result = accepted_or_ours(lambda: shape_bounds([state[0]], [state[1]], box[0], T), ProblemError)
    if result is not None:
        lower, upper = result
        assert np.all(np.isfinite(lower)) and np.all(np.isfinite(upper)) and np.all(lower <= upper)


OPTIONS = [(m, o) for m in method_names() for o in method_options(m)]
SMALL = Problem.from_dict(PAPER)


@FAST
@given(st.sampled_from(OPTIONS), GARBAGE)
def test_garbage_in_a_method_option_raises_nothing_but_method_error(option, value):
    method, name = option
    accepted_or_ours(lambda: solve(SMALL, method, **{name: value}), MethodError)


@settings(max_examples=40, deadline=None)
@given(st.sampled_from([(g, f.name) for g, (_, cls) in GENERATORS.items() for f in fields(cls)
                        if f.name not in ("count", "seed")]), GARBAGE_JSON)
def test_garbage_in_a_generator_parameter_raises_nothing_but_problem_error(parameter, value):
    name, key = parameter
    accepted_or_ours(lambda: make_set(name, 2, 0, **{key: value}), ProblemError)


@FAST
@given(st.integers(min_value=-10**30, max_value=10**30) | st.floats())
def test_a_number_beyond_the_limit_is_rejected_and_one_within_is_kept(x):
    within = isinstance(x, int) and abs(x) <= VALUE_LIMIT or isinstance(x, float) and math.isfinite(x) and abs(
        x) <= VALUE_LIMIT
    result = accepted_or_ours(lambda: Task(J=[[x]], xdd=[0.0]), ProblemError)
    assert (result is not None) == within
    if within:
        assert result.J[0, 0] == float(x)
