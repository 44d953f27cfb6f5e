"""The run folder is a small database: damaged chunks are moved aside and solved again, a
resume refuses other settings or an empty folder, a live run keeps a second one off its
folder, and a run killed with SIGKILL leaves none of its processes behind."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from sns_vs_qp.benchmark.runner import COLUMNS, run_benchmark, run_identity
from sns_vs_qp.benchmark.specs import MethodSpec
from sns_vs_qp.benchmark.store import FolderError, RunFolder
from sns_vs_qp.cli import main
from sns_vs_qp.problem_sets import make_set

#: Deterministic methods: a resumed run gives their statuses and scales again, bit for bit.
SPECS = [MethodSpec("sns", "sns"), MethodSpec("tp-clip", "tp-clip"),
         MethodSpec("qp-cascade[quadprog]", "qp-cascade", {"backend": "quadprog"})]
KEYS = ["set", "problem_id", "method", "level"]


@pytest.fixture(scope="module")
def sets():
    return [make_set("paper-4r"), make_set("random", 20, 3)]


@pytest.fixture(scope="module")
def whole(sets, tmp_path_factory):
    return run_benchmark(sets, SPECS, tmp_path_factory.mktemp("whole"), repeats=1, chunk_size=5, progress=False,
                         isolated=False)


def _numbers(frame):
    return frame[[*KEYS, "status", "scale"]].sort_values(KEYS).reset_index(drop=True)


@pytest.mark.slow
@pytest.mark.parametrize("damage", ["deleted", "truncated", "garbage", "every chunk"])
def test_a_damaged_folder_is_resumed_to_the_whole_run(sets, whole, tmp_path, damage, capsys):
    run_benchmark(sets, SPECS, tmp_path, repeats=1, chunk_size=5, progress=False, isolated=False)
    parts = sorted((tmp_path / "parts").glob("random-*.parquet"))
    assert [p.name for p in parts] == [f"random-{a:06d}-{a + 4:06d}.parquet" for a in (0, 5, 10, 15)]
    victim = parts[1]
    if damage == "deleted":
        victim.unlink()
    elif damage == "truncated":
        victim.write_bytes(victim.read_bytes()[:200])
    elif damage == "garbage":
        victim.write_bytes(os.urandom(4096))
    else:
        for part in parts:
            part.write_bytes(b"PAR1 not a parquet file")
    resumed = run_benchmark(sets, SPECS, tmp_path, repeats=1, chunk_size=5, resume=True, progress=False,
                            isolated=False)
    assert not resumed.duplicated(KEYS).any()
    pd.testing.assert_frame_equal(_numbers(resumed), _numbers(whole))
    final = pd.read_parquet(tmp_path / "results.parquet")
    pd.testing.assert_frame_equal(_numbers(final), _numbers(whole))
    moved = sorted((tmp_path / "parts" / "damaged").glob("*")) if damage != "deleted" else []
    assert len(moved) == {"deleted": 0, "truncated": 1, "garbage": 1, "every chunk": 4}[damage]
    if moved:
        assert "moved to" in capsys.readouterr().err
    again = run_benchmark(sets, SPECS, tmp_path, repeats=1, chunk_size=5, resume=True, progress=False,
                          isolated=False)  # nothing left to do: the same rows
    pd.testing.assert_frame_equal(_numbers(again), _numbers(whole))


def test_resume_refuses_other_settings_and_an_empty_folder(sets, tmp_path):
    run_benchmark(sets, SPECS, tmp_path, repeats=1, chunk_size=5, progress=False, isolated=False)
    with pytest.raises(FolderError, match="holds a run already"):
        run_benchmark(sets, SPECS, tmp_path, repeats=1, progress=False, isolated=False)
    with pytest.raises(FolderError, match=r"repeats: 1 -> 2"):
        run_benchmark(sets, SPECS, tmp_path, repeats=2, resume=True, progress=False, isolated=False)
    with pytest.raises(FolderError, match=r"sets\.random\.count: 20 -> 21"):
        run_benchmark([sets[0], make_set("random", 21, 3)], SPECS, tmp_path, repeats=1, resume=True, progress=False)
    with pytest.raises(FolderError, match=r"methods\.sns-fast"):
        run_benchmark(sets, [*SPECS, MethodSpec("sns-fast", "sns-fast")], tmp_path, repeats=1, resume=True,
                      progress=False)
    with pytest.raises(FolderError, match="no run to resume"):
        run_benchmark(sets, SPECS, tmp_path / "empty", repeats=1, resume=True, progress=False)


def test_a_live_run_keeps_a_second_one_off_its_folder(sets, tmp_path):
    identity = run_identity(sets, SPECS, 1)
    first = RunFolder.open(tmp_path, identity, False, list(COLUMNS))
    try:
        with pytest.raises(FolderError, match=f"in use by a run that is still alive \\(pid {os.getpid()}\\)"):
            RunFolder.open(tmp_path, identity, True, list(COLUMNS))
    finally:
        first.close()
    RunFolder.open(tmp_path, identity, True, list(COLUMNS)).close()  # released: the resume may claim it


@pytest.mark.slow
def test_the_cli_refuses_in_one_line(tmp_path, capsys):
    out = tmp_path / "run"
    args = ["run", "--quick", "--count", "3", "--sets", "random", "--methods", "sns", "--no-closed-loop",
            "--no-sweep", "--no-progress", "--jobs", "1", "--out", str(out)]
    assert main(args) == 0
    capsys.readouterr()
    assert main(args) == 2
    assert "holds a run already" in capsys.readouterr().err
    assert main([*args[:2], "--count", "4", *args[4:], "--resume"]) == 2
    err = capsys.readouterr().err
    assert "--resume with other settings" in err and "count: 3 -> 4" in err
    assert main([*args[:-1], str(tmp_path / "nothing"), "--resume"]) == 2
    assert "no run to resume" in capsys.readouterr().err
    (tmp_path / "file").write_text("x")
    assert main([*args[:-1], str(tmp_path / "file")]) == 2
    assert "is a file, not a folder" in capsys.readouterr().err


def _processes_with(token: str) -> list[int]:
    """The processes whose environment holds ``token``."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if token.encode() in (entry / "environ").read_bytes():
                    found.append(int(entry.name))
            except OSError:
                pass
    return found


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_run_killed_with_sigkill_leaves_no_process_behind(tmp_path):
    token = f"SNS_VS_QP_TEST_RUN={os.getpid()}-{time.monotonic_ns()}"
    env = {**os.environ, token.split("=")[0]: token.split("=")[1],
           "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    command = [sys.executable, "-m", "sns_vs_qp", "run", "--quick", "--no-closed-loop", "--no-progress", "--jobs",
               "2", "--out", str(tmp_path / "run")]
    run = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 300
        while not list((tmp_path / "run" / "parts").glob("*.parquet")):  # its workers are busy
            assert run.poll() is None and time.monotonic() < deadline
            time.sleep(0.2)
        assert len(_processes_with(token)) >= 5  # the run, 2 joblib processes, their isolated workers
        run.send_signal(signal.SIGKILL)
        run.wait()
        deadline = time.monotonic() + 10
        while _processes_with(token) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert _processes_with(token) == []
    finally:
        for pid in _processes_with(token):
            os.kill(pid, signal.SIGKILL)
