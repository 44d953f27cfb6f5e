"""The runner: tidy Parquet with the documented columns, chunks kept on interrupt, resume,
failing methods as statuses, a lost chunk worker, joblib and Dask executors and both isolations
giving the same numbers."""

import numpy as np
import pandas as pd
import pytest

from sns_vs_qp import solve
from sns_vs_qp.benchmark import runner as benchmark
from sns_vs_qp.benchmark.runner import COLUMNS, MethodSpec, run_benchmark, sequential, with_dask, with_joblib
from sns_vs_qp.methods import registry
from sns_vs_qp.methods.qp.backends import WorkerLost
from sns_vs_qp.problem_sets import make_set

SPECS = [MethodSpec("sns", "sns"), MethodSpec("tp-clip", "tp-clip"), MethodSpec("qp-cascade[proxqp]", "qp-cascade")]
NUMBERS = ["set", "problem_id", "method", "level", "status", "scale", "reference_scale", "task_error", "agree"]


@pytest.fixture(scope="module")
def sets():
    return [make_set("paper-4r"), make_set("random", 12, 1)]


@pytest.fixture(scope="module")
def baseline(sets, tmp_path_factory):
    return run_benchmark(sets, SPECS, tmp_path_factory.mktemp("base"), repeats=2, chunk_size=4, progress=False)


def _numbers(frame):
    return frame[NUMBERS].sort_values(["set", "problem_id", "method", "level"]).reset_index(drop=True)


def test_columns_and_rows(baseline, tmp_path):
    assert list(baseline.columns) == list(COLUMNS)
    levels = sum(p.levels for s in [make_set("paper-4r"), make_set("random", 12, 1)] for p in s)
    assert len(baseline) == levels * len(SPECS)
    assert set(baseline["status"]) <= {"optimal", "scaled", "clipped", "infeasible"}
    paper = baseline[(baseline["set"] == "paper-4r") & (baseline["method"] == "sns")]
    np.testing.assert_allclose(paper["scale"], [1.0, 1.0])
    assert paper["agree"].all()
    assert (baseline["repeats"] == 2).all()


def test_results_file_is_parquet_with_the_columns(sets, tmp_path):
    run_benchmark(sets[:1], SPECS[:1], tmp_path, repeats=1, progress=False)
    frame = pd.read_parquet(tmp_path / "results.parquet")
    assert list(frame.columns) == list(COLUMNS) and len(frame) == 2


def test_interrupt_keeps_finished_chunks_and_resume_completes(sets, baseline, tmp_path):
    def interrupted(chunks, specs, repeats, isolation):
        for number, rows in enumerate(sequential(chunks, specs, repeats, isolation)):
            if number == 2:
                raise KeyboardInterrupt
            yield rows

    with pytest.raises(KeyboardInterrupt):
        run_benchmark(sets, SPECS, tmp_path, repeats=2, chunk_size=4, executor=interrupted, progress=False)
    kept = pd.read_parquet(tmp_path / "results.parquet")
    assert kept[["set", "problem_id"]].drop_duplicates().shape[0] == 5  # paper-4r, then a chunk of 4
    resumed = run_benchmark(sets, SPECS, tmp_path, repeats=2, chunk_size=4, resume=True, progress=False)
    pd.testing.assert_frame_equal(_numbers(resumed), _numbers(baseline))


def test_failing_method_is_a_status(sets, tmp_path, monkeypatch):
    def explode(problem):
        if problem.n > 5:
            raise RuntimeError(f"cannot do n = {problem.n}")
        return registry._REGISTRY["sns"].func(problem)

    monkeypatch.setitem(registry._REGISTRY, "explodes", _info("explodes", explode))  # here: not in a chunk worker
    frame = run_benchmark(sets, [MethodSpec("explodes", "explodes")], tmp_path, repeats=1, progress=False,
                          isolation="qp")
    failed = frame[frame["status"] == "failed"]
    assert len(failed) and failed["error"].str.contains("RuntimeError: cannot do n =").all()
    assert (frame.loc[frame["status"] != "failed", "error"] == "").all()
    assert frame["problem_id"].nunique() == 12  # the run went on


def test_every_qp_in_the_watchdog_gives_the_same_numbers(sets, baseline, tmp_path):
    frame = run_benchmark(sets, SPECS, tmp_path, repeats=2, chunk_size=4, isolation="qp", progress=False)
    pd.testing.assert_frame_equal(_numbers(frame), _numbers(baseline))


def test_a_lost_chunk_worker_is_solved_again_with_the_qp_watchdog(sets, baseline, tmp_path, monkeypatch):
    lost = []

    def crash(func, args, deadline):
        lost.append(deadline)
        raise WorkerLost("the worker process died", timed_out=False)

    monkeypatch.setattr(benchmark._CHUNK_WORKER, "run", crash)
    with pytest.warns(RuntimeWarning, match="chunk worker the worker process died; solving the chunk again"):
        frame = run_benchmark(sets, SPECS, tmp_path, repeats=2, chunk_size=4, progress=False)
    assert len(lost) == 4  # paper-4r, then 12 random problems in chunks of 4
    pd.testing.assert_frame_equal(_numbers(frame), _numbers(baseline))


def test_joblib_gives_the_same_numbers(sets, baseline, tmp_path):
    frame = run_benchmark(sets, SPECS, tmp_path, repeats=2, chunk_size=4, executor=with_joblib(2), progress=False)
    pd.testing.assert_frame_equal(_numbers(frame), _numbers(baseline))


def test_dask_local_cluster_gives_the_same_numbers(sets, baseline, tmp_path):
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster, Client(cluster) as c:
        frame = run_benchmark(sets, SPECS, tmp_path, repeats=2, chunk_size=4, executor=with_dask(c), progress=False)
    pd.testing.assert_frame_equal(_numbers(frame), _numbers(baseline))


def _info(name, func):
    return registry.MethodInfo(name, func, "direction", True, 1e-9)


def _fake(status, solve_time):
    def method(problem):
        sol = registry._REGISTRY["sns"].func(problem)
        sol.status, sol.solve_time = status, solve_time
        return sol
    return method


@pytest.mark.parametrize(("status", "solve_time", "calls"), [
    ("scaled", 1e-5, 5), ("timeout", 1e-5, 1), ("failed", 1e-5, 1), ("scaled", 0.002, 3), ("scaled", 0.01, 1)])
def test_timing_repeats_stop_on_failure_and_past_the_budget(sets, monkeypatch, status, solve_time, calls):
    monkeypatch.setitem(registry._REGISTRY, "fake", _info("fake", _fake(status, solve_time)))
    _, median, _, made = benchmark.timed_solve(MethodSpec("fake", "fake"), sets[1][0], repeats=5)
    assert made == calls and median == solve_time  # REPEAT_BUDGET = 5 ms: 2 ms, 2 ms, 2 ms, stop


def test_the_repeats_of_a_qp_hierarchy_ask_the_same_level_qps(sets):
    for problem in sets[1]:
        first = solve(problem, "qp-cascade", backend="quadprog", watchdog=False)
        fresh = solve(problem, "qp-cascade", backend="quadprog", watchdog=False)
        asked, again = first.extras["resolve"][3], fresh.extras["resolve"][3]
        assert len(asked) == problem.levels
        for (qp, _), (qp2, _) in zip(asked, again):
            for name in ("P", "q", "A", "b", "G", "h", "lb", "ub"):
                a, b = getattr(qp, name), getattr(qp2, name)
                assert (a is None and b is None) or np.array_equal(a, b)
        again = benchmark.solve_again(first, 3, 1.0)
        assert len(again) == 3 and min(again) > 0.0
        assert benchmark.solve_again(first, 3, 0.0) == []  # no budget left
    watched = solve(sets[1][0], "qp-cascade", backend="proxqp")
    assert len(benchmark.solve_again(watched, 2, 1.0)) == 2  # both repeats in the watchdog's worker
    assert benchmark.solve_again(solve(sets[1][0], "sns"), 3, 1.0) is None
