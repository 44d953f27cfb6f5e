"""A catalogue of malformed command lines and files, through ``main``: each case prints one line
on standard error (argparse's usage lines may come before it) and exits with status 2, before
any work is done; ``--debug`` lets the error through with its traceback; an error that is not
the package's own is one line too; Ctrl-C says what was kept, or the command that resumes.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
from helpers import PAPER_4R_FILE
from helpers import paper_4r_task_data as _task_data

from sns_vs_qp.cli import main
from sns_vs_qp.errors import ProblemError
from sns_vs_qp.problem_sets import make_set, save_set
from sns_vs_qp.report.read import REPORT_COLUMNS


def _results(rows: int = 1) -> pd.DataFrame:
    """A results table with the columns the report reads, of their kinds."""
    values = {"text": "x", "integer": 0, "number": 0.5, "bool": True, "list": np.zeros(2)}
    return pd.DataFrame({c: [values[k]] * rows for c, k in REPORT_COLUMNS.items()})


def _run_folder(tmp_path, results=None, raw: bytes | None = None, run_json: str | None = None):
    folder = tmp_path / "run"
    folder.mkdir()
    if raw is not None:
        (folder / "results.parquet").write_bytes(raw)
    elif results is not None:
        results.to_parquet(folder / "results.parquet")
    if run_json is not None:
        (folder / "run.json").write_text(run_json)
    return str(folder)


def _valid_results(tmp_path) -> bytes:
    _results().to_parquet(tmp_path / "valid.parquet")
    return (tmp_path / "valid.parquet").read_bytes()


def _file(tmp_path, name: str, data: bytes | str = b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe") -> str:
    path = tmp_path / name
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return str(path)


def _paper_set(tmp_path) -> str:
    save_set(make_set("paper-4r"), tmp_path / "s.jsonl")
    return str(tmp_path / "s.jsonl")


# (id, argv from tmp_path, words in the last line of standard error)
CLI_CASES = [
    ("report corrupt results", lambda t: ["report", _run_folder(t, raw=_valid_results(t)[:-40])], ["Parquet"]),
    ("report empty results", lambda t: ["report", _run_folder(t, raw=b"")], ["results.parquet", "Parquet"]),
    ("report JSON results", lambda t: ["report", _run_folder(t, raw=b'{"a": 1}')], ["results.parquet", "Parquet"]),
    ("report results a folder", lambda t: ["report", str((t / "x.parquet").mkdir() or t / "x.parquet")],
     ["x.parquet", "folder"]),
    ("report wrong columns", lambda t: ["report", _run_folder(t, pd.DataFrame({"a": [1], "b": [2]}))],
     ["lacks", "set"]),
    ("report missing column", lambda t: ["report", _run_folder(t, _results().drop(columns="qdd"))],
     ["lacks the column(s) qdd"]),
    ("report column of wrong kind", lambda t: ["report", _run_folder(t, _results().assign(scale="high"))],
     ["'scale'", "number"]),
    ("report zero rows", lambda t: ["report", _run_folder(t, _results().iloc[:0])], ["no rows"]),
    ("report corrupt run.json", lambda t: ["report", _run_folder(t, _results(), run_json='{"date": ')],
     ["run.json", "not JSON"]),
    ("report run.json a list", lambda t: ["report", _run_folder(t, _results(), run_json="[1]")],
     ["run.json", "object"]),
    ("report no results", lambda t: ["report", str(t)], ["results.parquet", "no such file"]),
    ("report --out into a missing folder", lambda t: ["report", _run_folder(t, _results()), "--out",
                                                      str(t / "no" / "r.html")], ["--out", "does not exist"]),
    ("problems make --out into a missing folder", lambda t: ["problems", "make", "random", "--count", "2",
                                                             "--out", str(t / "no" / "s.jsonl")],
     ["--out", "does not exist"]),
    ("problems make --count 0", lambda t: ["problems", "make", "random", "--count", "0", "--out", str(t / "s")],
     ["--count", "0"]),
    ("problems make bad parameter", lambda t: ["problems", "make", "lwr", "--count", "2", "--out", str(t / "s"),
                                               "--param", "speed=fast"], ["'speed'", "'fast'"]),
    ("problems make unknown parameter", lambda t: ["problems", "make", "lwr", "--count", "2", "--out", str(t / "s"),
                                                   "--param", "sped=0.1"], ["unknown parameter 'sped'"]),
    ("problems show a binary file", lambda t: ["problems", "show", _file(t, "s.jsonl")], ["s.jsonl", "UTF-8"]),
    ("problems show an empty file", lambda t: ["problems", "show", _file(t, "s.jsonl", b"")], ["empty file"]),
    ("solve a binary file", lambda t: ["solve", _file(t, "p.json")], ["p.json", "UTF-8"]),
    ("solve a missing file", lambda t: ["solve", str(t / "p.json")], ["p.json", "no such file"]),
    ("solve a problem with drfit", lambda t: ["solve", _file(t, "p.json", json.dumps(_task_data(drfit=[0, 0])))],
     ["'drfit'", "'drift'"]),
    ("solve unknown method", lambda t: ["solve", str(PAPER_4R_FILE), "--method", "snss"], ["unknown method 'snss'"]),
    ("solve --index outside", lambda t: ["solve", _paper_set(t), "--index", "5"], ["--index 5", "1 problems"]),
    ("solve --index negative", lambda t: ["solve", str(PAPER_4R_FILE), "--index", "-1"], ["--index", "-1"]),
    ("run --out onto a file", lambda t: ["run", "--out", _file(t, "f"), "--no-progress"], ["is a file"]),
    ("run --repeats -1", lambda t: ["run", "--quick", "--repeats", "-1", "--out", str(t / "run")], ["--repeats"]),
    ("run --repeats 0", lambda t: ["run", "--quick", "--repeats", "0", "--out", str(t / "run")], ["--repeats", "0"]),
    ("run --count 0", lambda t: ["run", "--quick", "--count", "0", "--out", str(t / "run")], ["--count", "0"]),
    ("run --jobs 0", lambda t: ["run", "--quick", "--jobs", "0", "--out", str(t / "run")], ["--jobs", "0"]),
    ("run --jobs a word", lambda t: ["run", "--quick", "--jobs", "all", "--out", str(t / "run")], ["--jobs", "'all'"]),
    ("run --jobs too negative", lambda t: ["run", "--quick", "--jobs", "-100000", "--out", str(t / "run")],
     ["jobs", "-100000"]),
    ("run --methods unknown", lambda t: ["run", "--methods", "snss", "--out", str(t / "run")], ["--methods", "snss"]),
    ("run --methods wrong label", lambda t: ["run", "--methods", "qp-weighted[quadprog,x]", "--out", str(t / "run")],
     ["--methods", "'x' is not a backend"]),
    ("run --resume without --out", lambda t: ["run", "--resume"], ["--resume", "--out"]),
    ("simulate --trajectory into a missing folder", lambda t: ["simulate", "S4", "--trajectory",
                                                               str(t / "no" / "t.csv")], ["--trajectory", "not exist"]),
    ("simulate --max-time negative", lambda t: ["simulate", "S4", "--max-time", "-1"], ["max_time", "-1"]),
    ("simulate --max-time inf", lambda t: ["simulate", "S4", "--max-time", "inf"], ["max_time", "inf"]),
    ("simulate --epsilon 0", lambda t: ["simulate", "S4", "--epsilon", "0"], ["epsilon", "0"]),
    ("simulate --a-max-factor negative", lambda t: ["simulate", "S4", "--preset", "paper-calibrated",
                                                    "--a-max-factor", "-2"], ["a_max_factor", "-2"]),
    ("simulate --hexagon-shift nan", lambda t: ["simulate", "S4", "--hexagon-shift", "0", "nan"],
     ["hexagon_shift", "nan"]),
    ("simulate --preset unknown", lambda t: ["simulate", "S4", "--preset", "calibrated"], ["--preset", "calibrated"]),
    ("bench --rounds 0", lambda t: ["bench", "--rounds", "0"], ["--rounds", "0"]),
    ("bench --count -3", lambda t: ["bench", "--count", "-3"], ["--count", "-3"]),
    ("no command", lambda t: [], ["command"]),
]


def _exit_status(argv) -> int:
    try:
        return main(argv)
    except SystemExit as exc:  # argparse
        return exc.code


@pytest.mark.parametrize("argv, words", [pytest.param(a, w, id=i) for i, a, w in CLI_CASES])
def test_the_command_line_says_what_is_wrong_in_one_line_with_status_2(argv, words, tmp_path, capsys):
    argv = argv(tmp_path)
    capsys.readouterr()
    assert _exit_status(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert lines, "nothing on standard error"
    *usage, last = lines
    assert all(line.startswith(("usage: ", " ")) for line in usage), captured.err  # argparse's usage lines
    assert "error: " in last and "Traceback" not in captured.err
    for word in words:
        assert word in last, (word, last)
    if "--out" in argv and argv[0] == "run":
        assert not (tmp_path / "run").exists()  # refused before any work


def test_debug_raises_the_error_instead_of_printing_one_line(tmp_path):
    for argv in (["--debug", "solve", str(tmp_path / "p.json")], ["solve", str(tmp_path / "p.json"), "--debug"]):
        with pytest.raises(ProblemError, match="no such file"):
            main(argv)


def test_an_unexpected_error_is_one_line_with_status_2_too(tmp_path, capsys, monkeypatch):
    """An error that is not the package's own (a bug) still ends in one line and status 2."""
    import sns_vs_qp.cli as cli

    def broken(args):
        raise KeyError("a\nb")

    monkeypatch.setattr(cli, "cmd_methods", broken)
    assert main(["methods"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "KeyError" in err and "--debug" in err
    with pytest.raises(KeyError):
        main(["methods", "--debug"])


def _default_sigint() -> None:
    """In the child before exec: SIGINT as a terminal gives it, whatever this process inherited
    (a shell's background job ignores SIGINT, and so would the command)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _interrupt(argv: list[str], ready, tmp_path) -> tuple[int, str]:
    """Run ``python -m sns_vs_qp argv``, send it SIGINT once ``ready()``, return (status, stderr)."""
    process = subprocess.Popen([sys.executable, "-m", "sns_vs_qp", *argv], stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, text=True, cwd=tmp_path, preexec_fn=_default_sigint)
    deadline = time.monotonic() + 120
    while not ready() and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.1)
    process.send_signal(signal.SIGINT)
    try:
        _, err = process.communicate(timeout=120)
    finally:  # a command that did not stop is not left running
        if process.poll() is None:
            process.kill()
            process.wait()
    return process.returncode, err


@pytest.mark.slow
def test_ctrl_c_in_problems_make_writes_nothing_and_says_so(tmp_path):
    out = tmp_path / "big.jsonl"
    started = time.monotonic()
    status, err = _interrupt(["problems", "make", "random", "--count", "10000000", "--out", str(out)],
                             lambda: time.monotonic() > started + 8, tmp_path)
    assert status == 130 and err.splitlines() == [f"interrupted: {out} was not written"], err
    assert not out.exists() and not list(tmp_path.glob(".*tmp"))


@pytest.mark.slow
def test_ctrl_c_in_a_run_gives_the_command_that_resumes(tmp_path):
    folder = tmp_path / "run"
    status, err = _interrupt(["run", "--quick", "--count", "8", "--no-closed-loop", "--jobs", "1", "--no-progress",
                              "--out", str(folder)], lambda: (folder / "sets" / "lwr.jsonl").exists(), tmp_path)
    assert status == 130, err
    assert err.splitlines()[-1] == (
        f"interrupted: what was finished is kept in {folder}; resume with: python -m sns_vs_qp run --quick "
        f"--count 8 --jobs 1 --no-progress --no-closed-loop --resume --out {folder}"), err
