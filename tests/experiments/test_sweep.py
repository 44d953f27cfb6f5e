"""The sweep (docs/sweep.md): its problem set, its numbers (the verdict's rule, fitted exponents,
crossovers, cut points), and the sweep itself on joblib and on a Dask cluster, resumed, and
reported from its folder alone or inside the main run's report."""

import shutil

import numpy as np
import pandas as pd
import pytest

from sns_vs_qp import solve
from sns_vs_qp.benchmark.runner import COLUMNS
from sns_vs_qp.benchmark.settings import ExecutionSettings
from sns_vs_qp.benchmark.store import FolderError
from sns_vs_qp.benchmark.sweep import SLOW, SweepPoint, grid, random_point, run_sweep
from sns_vs_qp.cli import main
from sns_vs_qp.errors import ProblemError, RunFolderError
from sns_vs_qp.problem_sets import make_set
from sns_vs_qp.report import summary, sweep_summary
from sns_vs_qp.tolerances import AGREE_TOL

# ---------------------------------------------------------------------------- the sweep set


@pytest.mark.parametrize("n", [7, 28, 100])
def test_the_sweep_set_draws_the_documented_stacks(n):
    problems = make_set("sweep", 200, 3, n=n)
    m_max = max(1, n // 6)
    assert all(p.n == n and 2 <= p.levels <= 4 and all(1 <= m <= m_max for m in p.sizes) for p in problems)
    assert {p.levels for p in problems} == {2, 3, 4}
    assert {m for p in problems for m in p.sizes} == set(range(1, m_max + 1))
    feasible = sum(p.meta["kind"] == "feasible" for p in problems)
    assert 70 <= feasible <= 130  # half of 200, binomial: 5 standard deviations either way
    widths = np.concatenate([p.upper - p.lower for p in problems])  # w (u + l), u, l in [0.5, 1.5], w in [0.5, 5]
    assert 0.5 <= widths.min() and widths.max() <= 3 * 5.0 and widths.max() > 3 * 4.0


def test_a_sweep_problem_depends_only_on_its_seed_and_index():
    few, many = make_set("sweep", 3, 5, n=14), make_set("sweep", 9, 5, n=14)
    for a, b in zip(few, many):
        assert a.to_dict() == b.to_dict()
    assert make_set("sweep", 3, 6, n=14)[0].to_dict() != few[0].to_dict()


def test_the_sweep_axes_fix_levels_task_sizes_and_box_width():
    problems = make_set("sweep", 30, 0, n=28, levels_min=3, levels_max=3, task_size_min=2, task_size_max=2,
                        box_width_min=1.5, box_width_max=1.5)
    assert all(p.sizes == (2, 2, 2) for p in problems)
    widths = np.concatenate([p.upper - p.lower for p in problems])  # 1.5 (u + l), u, l in [0.5, 1.5]
    assert 1.5 - 1e-12 <= widths.min() and widths.max() <= 3 * 1.5 + 1e-12


def test_a_feasible_sweep_stack_is_executed_by_the_reference_at_its_known_scale_or_more():
    problems = [p for p in make_set("sweep", 8, 2, n=14) if p.meta["kind"] == "feasible"]
    assert len(problems) == 4
    for p in problems:
        scales = solve(p, "qp-cascade", exact=True).scales
        assert scales[0] >= p.meta["s_min"] - AGREE_TOL


@pytest.mark.parametrize("params, words", [
    ({"n": 0}, ["n", "0"]),
    ({"levels_min": 3, "levels_max": 2}, ["levels_min", "3", "2"]),
    ({"task_size_min": 5}, ["task_size_min", "5"]),
    ({"n": 10, "levels_max": 200}, ["10 n"]),
    ({"box_width_min": 0.0}, ["box_width_min"]),
    ({"share_feasible": 1.5}, ["share_feasible", "1.5"]),
])
def test_wrong_sweep_parameters_are_named(params, words):
    with pytest.raises(ProblemError) as raised:
        make_set("sweep", 2, 0, **params)
    assert all(w in str(raised.value) for w in words)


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


# ---------------------------------------------------------------------------- the numbers


def _frame(calls: dict[str, list[tuple]], set_name="s", n=7) -> pd.DataFrame:
    """Results of one level per problem: ``method -> [(call_time, honest, agree, status), ...]``;
    a ``timeout`` is the runner's (no timed call), a ``late`` the solver's own time limit."""
    rows = []
    for method, values in calls.items():
        for i, (call, honest, agree, status) in enumerate(values):
            rows.append({"set": set_name, "problem_id": i, "method": method, "level": 0, "n": n, "levels": 1,
                         "status": "timeout" if status == "late" else status, "repeats": int(status != "timeout"),
                         "call_time": call, "solve_time": call / 2, "honest": honest,
                         "honesty_clause": "" if honest else "box", "agree": agree, "priority_kept": True,
                         "lex_gap": 0.0})
    return pd.DataFrame(rows)


def test_the_verdict_picks_the_most_honest_then_agreeing_then_fastest_of_those_that_fit():
    ten = range(10)
    frame = _frame({
        "fast-disagreeing": [(0.2e-3, True, i < 5, "optimal") for i in ten],
        "slower-agreeing": [(0.8e-3, True, i < 9, "optimal") for i in ten],
        "fastest-dishonest": [(0.1e-3, i > 0, True, "optimal") for i in ten],
        "too-slow": [(0.5e-3 if i < 9 else 3e-3, True, True, "optimal") for i in ten],
        "one-failed": [(0.1e-3, True, True, "failed" if i == 3 else "optimal") for i in ten],
    })
    table = summary.verdict(frame).set_index("method")
    assert table.loc["slower-agreeing", "rank"] == 1
    assert table.loc["fast-disagreeing", "rank"] == 2
    assert table.loc["fastest-dishonest", "rank"] == 3
    assert not table.loc["too-slow", "fits"] and table.loc["too-slow", "rank"] == 0
    assert table.loc["too-slow", "call_p99_us"] > 1e3
    assert not table.loc["one-failed", "fits"] and table.loc["one-failed", "failed"] == 1
    picks = summary.verdict_picks(summary.verdict(frame))
    assert picks.to_dict("records")[0] == {
        "group": "s", "size": "n = 7", "pick": "slower-agreeing", "call_p99_us": pytest.approx(800.0),
        "honest_rate": 1.0, "agree_rate": 0.9, "priority_kept_rate": 1.0,
        "also_fit": "fast-disagreeing, fastest-dishonest"}


def test_the_verdict_groups_by_set_and_size_and_says_when_none_fits():
    slow = _frame({"a": [(2e-3, True, True, "optimal")] * 3}, "robot", 30)
    mixed = pd.concat([_frame({"a": [(1e-4, True, True, "optimal")]}, "r", n) for n in (3, 12)])
    mixed["problem_id"] = [0, 1]
    picks = summary.verdict_picks(summary.verdict(pd.concat([slow, mixed], ignore_index=True)))
    assert picks[["group", "size", "pick"]].values.tolist() == [["robot", "n = 30", ""], ["r", "n 3-12", "a"]]


def test_the_fitted_exponent_of_a_cubic_is_three():
    n = np.array([7, 14, 28, 56, 100])
    assert sweep_summary.fitted_exponent(n, 2.5e-6 * n ** 3.0) == pytest.approx(3.0, abs=1e-12)
    assert np.isnan(sweep_summary.fitted_exponent([7, 7], [1.0, 2.0]))


def test_two_curves_cross_where_their_ratio_changes_sign():
    n = np.array([10.0, 50.0, 200.0, 1000.0])
    assert sweep_summary.crossovers(n, n ** 2, 100 * n) == [pytest.approx(100.0)]
    assert sweep_summary.crossovers(n, n, 2 * n) == []


def test_a_point_cut_by_a_time_limit_is_marked_and_left_out_of_the_fit():
    frames = []
    for n in (56, 7, 28, 14):  # in no order
        calls = {"cubic": [(1e-9 * n ** 3, True, True, "late" if n == 14 and i == 0 else "optimal")
                           for i in range(3)],
                 "cut": [(1e-9 * n ** 3, True, True, "timeout" if n == 56 and i == 0 else "optimal")
                         for i in range(3)]}
        frames.append(_frame(calls, f"sweep-n{n}", n))
    results = pd.concat(frames, ignore_index=True)
    points = [{"label": f"sweep-n{n}", "source": "random stacks", "axis": "n", "value": n} for n in (7, 14, 28, 56)]
    points.append({"label": "lwr", "source": "lwr", "axis": "source", "value": None})
    table = sweep_summary.curves(results, points)
    assert table.loc[table["cut"], ["method", "n"]].values.tolist() == [["cut", 56.0]]  # not the solver's own limit
    assert table.loc[table["method"] == "cubic", "n"].tolist() == [7.0, 14.0, 28.0, 56.0]
    fits = sweep_summary.exponents(table).set_index("method")
    assert fits.loc["cubic", "exponent"] == pytest.approx(3.0) and fits.loc["cut", "exponent"] == pytest.approx(3.0)
    assert fits.loc["cut", "n_fitted"] == "7, 14, 28" and fits.loc["cut", "cut"] == "56"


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
