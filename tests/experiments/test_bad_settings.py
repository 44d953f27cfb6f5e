"""Malformed settings of the experiments: the closed loop's ``Settings`` and the main job's
``RunSettings``. Each case of the catalogue raises the package's error with a message of one
line naming the field and the value (as tests/library/test_bad_inputs.py for the library);
garbage in any field is accepted or raises the package's error and nothing else (hypothesis,
as tests/library/test_properties.py)."""

from __future__ import annotations

from dataclasses import fields, replace

import pytest
from helpers import assert_error_names
from hypothesis import given
from hypothesis import strategies as st
from strategies import FAST, GARBAGE, accepted_or_ours

from sns_vs_qp.benchmark.main_job import RunSettings
from sns_vs_qp.closed_loop.scenarios import SETTINGS
from sns_vs_qp.errors import MethodError, ProblemError, RunFolderError


def _file(tmp_path):
    path = tmp_path / "p.json"
    path.write_text("x")
    return path


# (id, call, error, words in the message). A call takes no argument, or tmp_path when it
# writes files (its name then starts with "file").
SETTINGS_CASES = [
    ("settings max_time a string", lambda: replace(SETTINGS, max_time="5"), ProblemError, ["'max_time'", "'5'"]),
    ("settings hexagon_centre short", lambda: replace(SETTINGS, hexagon_centre=(0.1, 0.2)), ProblemError,
     ["hexagon_centre", "3"]),
    ("run repeats -1", lambda: RunSettings(repeats=-1), RunFolderError, ["repeats", "-1"]),
    ("run count 0", lambda: RunSettings(count=0), RunFolderError, ["count", "0"]),
    ("run jobs 0", lambda: RunSettings(jobs=0), RunFolderError, ["jobs", "0"]),
    ("run methods unknown", lambda: RunSettings(methods=("snss",)), MethodError, ["methods", "'snss'"]),
    ("run sets twice", lambda: RunSettings(sets=("lwr", "lwr")), RunFolderError, ["sets", "twice"]),
    ("file run out onto a file", lambda tmp_path: RunSettings(out=_file(tmp_path)), RunFolderError,
     ["out", "p.json", "is a file"]),
]


@pytest.mark.parametrize("call, error, words", [pytest.param(c, e, w, id=i) for i, c, e, w in SETTINGS_CASES])
def test_the_settings_name_what_is_wrong_in_one_line(call, error, words, tmp_path):
    assert_error_names(call, error, words, tmp_path)


@FAST
@given(st.sampled_from([f.name for f in fields(SETTINGS)]), GARBAGE)
def test_garbage_in_the_closed_loop_settings_raises_nothing_but_problem_error(field, value):
    accepted_or_ours(lambda: replace(SETTINGS, **{field: value}), ProblemError)


@FAST
@given(st.sampled_from([f.name for f in fields(RunSettings)]), GARBAGE)
def test_garbage_in_the_run_settings_raises_nothing_but_the_packages_error(field, value):
    accepted_or_ours(lambda: RunSettings(**{field: value}))
