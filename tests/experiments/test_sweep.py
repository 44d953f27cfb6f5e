"""The sweep (docs/sweep.md): its grids, and the sweep itself on joblib and on a Dask cluster,
resumed, and reported from its folder alone or inside the main run's report. Its problem set
is held by tests/library/test_sweep_set.py, the numbers its report gives by
tests/report/test_summary.py."""

import shutil

import pandas as pd
import pytest

from sns_vs_qp.benchmark.runner import COLUMNS
from sns_vs_qp.benchmark.settings import ExecutionSettings
from sns_vs_qp.benchmark.store import FolderError
from sns_vs_qp.benchmark.sweep import SLOW, SweepPoint, grid, random_point, run_sweep
from sns_vs_qp.cli import main
from sns_vs_qp.errors import RunFolderError

# ---------------------------------------------------------------------------- the grids


def test_the_grids_fit_the_documented_shape():
    quick, full = grid(True), grid(False)
    assert sorted(p.value for p in quick if p.axis == "n" and p.methods == "fast") == [7, 14, 28]
    assert sorted(p.value for p in quick if p.axis == "n" and p.methods == "slow") == [7, 14, 28]
    assert {(p.label, p.methods, p.count) for p in quick if p.params.get("robot") == "talos"} == {
        ("talos", "fast", 8), ("talos-subset", "slow", 3)}  # the default run's humanoid
    assert len({p.label for p in quick}) == len(quick)
    along = [p for p in full if p.axis == "n"]
    assert sorted({p.value for p in along}) == [7, 14, 28, 56, 100]
    assert [p.label for p in along if p.methods == "slow"] == ["sweep-n100-subset"]
    assert {p.axis for p in full} == {"n", "levels", "task size", "box width", "source"}
    assert len({p.label for p in full}) == len(full)
    with pytest.raises(RunFolderError, match="unknown generator"):
        SweepPoint("nonesuch")
    with pytest.raises(RunFolderError, match="count"):
        SweepPoint("sweep", {"n": 7, "count": 3})


# ---------------------------------------------------------------------------- the sweep itself

METHODS = ("sns-fast", "daqp-hier", "sns")
#: Columns that change from one run to the next: timings (and how many repeats fit their
#: budget), and where the rows were solved.
TIMINGS = ["solve_time", "call_time", "build_time", "repeats", "host", "yardstick_time"]


def _points():
    return [random_point(7, 3), random_point(14, 3, methods="fast"), random_point(14, 2, methods="slow"),
            SweepPoint("lwr", {"share_damping": 0.0}, 2, source="lwr [3, 1]", label="lwr-3-1"),
            SweepPoint("lwr", {"share_damping": 0.0}, 1, source="lwr [3, 1]", methods="slow", label="lwr-3-1-subset")]


def _rows(folder):
    frame = pd.read_parquet(folder / "results.parquet").drop(columns=TIMINGS)
    return frame.sort_values(["set", "problem_id", "method", "level"]).reset_index(drop=True)


@pytest.fixture(scope="module")
def joblib_sweep(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sweep") / "joblib"
    run_sweep(ExecutionSettings(out=folder, methods=METHODS, repeats=1, jobs=2, progress=False), _points())
    return folder


@pytest.mark.slow
def test_the_sweep_runs_each_point_with_its_methods_and_stamps_the_host(joblib_sweep):
    frame = pd.read_parquet(joblib_sweep / "results.parquet")
    assert list(frame.columns) == list(COLUMNS)
    methods = frame.groupby("set")["method"].agg(lambda m: sorted(set(m))).to_dict()
    assert methods == {"sweep-n7": sorted(METHODS), "sweep-n14": ["daqp-hier", "sns-fast"],
                       "sweep-n14-subset": ["sns"], "lwr-3-1": sorted(METHODS), "lwr-3-1-subset": ["sns"]}
    assert set(SLOW) & set(METHODS) == {"sns"}
    assert frame["host"].str.len().min() > 0 and (frame["yardstick_time"] > 0).all()
    assert frame.groupby("set")["problem_id"].nunique().to_dict() == {"sweep-n7": 3, "sweep-n14": 3,
                                                                       "sweep-n14-subset": 2, "lwr-3-1": 2,
                                                                       "lwr-3-1-subset": 1}


@pytest.mark.slow
def test_the_sweep_on_a_dask_cluster_gives_the_joblib_sweeps_rows(joblib_sweep, tmp_path):
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        folder = tmp_path / "dask"
        run_sweep(ExecutionSettings(out=folder, methods=METHODS, repeats=1, dask=cluster.scheduler_address,
                                    progress=False), _points())
    pd.testing.assert_frame_equal(_rows(folder), _rows(joblib_sweep))


@pytest.mark.slow
def test_a_resumed_sweep_solves_only_what_is_missing(joblib_sweep, tmp_path):
    folder = tmp_path / "copy"
    shutil.copytree(joblib_sweep, folder)
    (folder / ".lock").unlink()
    parts = sorted((folder / "parts").glob("*.parquet"))
    before = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in parts}
    settings = dict(out=folder, methods=METHODS, repeats=1, jobs=1, progress=False, resume=True)
    run_sweep(ExecutionSettings(**settings), _points())  # nothing missing: nothing solved again
    assert {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in sorted((folder / "parts").glob("*.parquet"))
            } == before
    lost = folder / "parts" / "sweep-n14-000000-000002.parquet"
    lost.unlink()
    run_sweep(ExecutionSettings(**settings), _points())
    after = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in sorted((folder / "parts").glob("*.parquet"))}
    assert set(after) == set(before) and after[lost.name] != before[lost.name]
    assert {k: v for k, v in after.items() if k != lost.name} == {k: v for k, v in before.items() if k != lost.name}
    pd.testing.assert_frame_equal(_rows(folder), _rows(joblib_sweep))
    with pytest.raises(FolderError, match="other settings"):
        run_sweep(ExecutionSettings(**settings), _points()[:2])


@pytest.mark.slow
def test_a_sweep_folder_alone_gives_the_verdict_and_the_section(joblib_sweep, tmp_path):
    copy = tmp_path / joblib_sweep.name  # the report names the folder
    shutil.copytree(joblib_sweep, copy)
    assert main(["report", str(joblib_sweep)]) == 0 and main(["report", str(copy)]) == 0
    html = (joblib_sweep / "report.html").read_text()
    assert html == (copy / "report.html").read_text()  # deterministic figures, from the folder alone
    assert html.index('id="verdict"') < html.index('id="sweep"')
    for text in ("Which method for my loop", "random stacks", "lwr [3, 1]", "n = 14", "Fitted exponents",
                 "sns-fast against daqp-hier", "ran on a subset", "the first 2 problems at n = 14",
                 "the first 1 problems of lwr [3, 1]"):
        assert text in html, text
    assert (joblib_sweep / "time-against-n.svg").read_bytes().startswith(b"<?xml")


@pytest.mark.slow
def test_the_main_run_holds_the_quick_sweep_and_its_report_the_section(tmp_path):
    folder = tmp_path / "run"
    argv = ["run", "--quick", "--count", "2", "--sets", "lwr", "--no-closed-loop", "--no-progress", "--repeats", "1",
            "--methods", "sns-fast", "--methods", "daqp-hier", "--out", str(folder)]
    assert main(argv) == 0
    sweep = pd.read_parquet(folder / "sweep" / "results.parquet")
    assert set(sweep["set"]) == {p.label for p in grid(True) if p.methods != "slow"}  # no slow method asked
    html = (folder / "report.html").read_text()
    assert html.index('id="verdict"') < html.index("<h2>Versions") < html.index('id="sweep"')
    assert "random stacks" in html and "n = 28" in html
    assert main([*argv, "--resume"]) == 0  # the sweep's folder is resumed with the run


def test_the_sweep_command_refuses_in_one_line(tmp_path, capsys):
    assert main(["sweep", "--resume"]) == 2
    assert "sweep --resume: give the folder" in capsys.readouterr().err
    assert main(["sweep", "--quick", "--resume", "--out", str(tmp_path / "none"), "--no-progress"]) == 2
    assert "no run to resume" in capsys.readouterr().err
