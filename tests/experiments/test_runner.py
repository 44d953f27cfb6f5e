"""The runner: tidy Parquet with the documented columns, chunks kept on interrupt, resume,
failing methods as statuses, a lost call recorded alone and the chunk going on, the timing
repeats and the whole call's time, joblib and Dask executors and the chunk worker giving
the numbers of the calling process, agreement on the rows and the rows' use."""

import dataclasses

import numpy as np
import pandas as pd
import pytest
from helpers import interrupted_after

from sns_vs_qp.benchmark import runner as benchmark
from sns_vs_qp.benchmark.executors import with_dask, with_joblib
from sns_vs_qp.benchmark.isolation import WorkerLost
from sns_vs_qp.benchmark.runner import COLUMNS, run_benchmark
from sns_vs_qp.benchmark.specs import REFERENCE, MethodSpec
from sns_vs_qp.methods import registry
from sns_vs_qp.methods.qp.cascade import comparable_levels
from sns_vs_qp.metrics import task_error
from sns_vs_qp.problem_sets import make_set
from sns_vs_qp.robots import LWR4
from sns_vs_qp.tolerances import AGREE_TOL, REPEAT_BUDGET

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


@pytest.mark.slow
def test_the_results_have_the_documented_columns_and_a_row_per_level_and_method(baseline, tmp_path):
    assert list(baseline.columns) == list(COLUMNS)
    levels = sum(p.levels for s in [make_set("paper-4r"), make_set("random", 12, 1)] for p in s)
    assert len(baseline) == levels * len(SPECS)
    assert set(baseline["status"]) <= {"optimal", "scaled", "clipped", "infeasible"}
    paper = baseline[(baseline["set"] == "paper-4r") & (baseline["method"] == "sns")]
    np.testing.assert_allclose(paper["scale"], [1.0, 1.0])
    assert paper["agree"].all()
    # two calls asked: the second is made unless the first whole call took REPEAT_BUDGET
    # (its median is then the first call's time)
    assert 2 in set(baseline["repeats"]) and set(baseline["repeats"]) <= {1, 2}
    assert (baseline.loc[baseline["repeats"] == 1, "call_time"] >= REPEAT_BUDGET).all()


def test_the_whole_call_takes_at_least_the_methods_own_time(baseline):
    assert (baseline["solve_time"] > 0.0).all()
    assert (baseline["call_time"] >= baseline["solve_time"]).all()


@pytest.mark.slow
def test_results_file_is_parquet_with_the_columns(sets, tmp_path):
    run_benchmark(sets[:1], SPECS[:1], tmp_path, repeats=1, progress=False)
    frame = pd.read_parquet(tmp_path / "results.parquet")
    assert list(frame.columns) == list(COLUMNS) and len(frame) == 2


def test_interrupt_keeps_finished_chunks_and_resume_completes(sets, baseline, tmp_path):
    with pytest.raises(KeyboardInterrupt):
        run_benchmark(sets, SPECS, tmp_path, repeats=2, chunk_size=4, executor=interrupted_after(2), progress=False)
    kept = pd.read_parquet(tmp_path / "results.parquet")
    assert kept[["set", "problem_id"]].drop_duplicates().shape[0] == 5  # paper-4r, then a chunk of 4
    resumed = run_benchmark(sets, SPECS, tmp_path, repeats=2, chunk_size=4, resume=True, progress=False)
    pd.testing.assert_frame_equal(_numbers(resumed), _numbers(baseline))


def test_a_failing_method_is_a_failed_row_and_the_run_goes_on(sets, tmp_path, monkeypatch):
    def explode(problem):
        if problem.n > 5:
            raise RuntimeError(f"cannot do n = {problem.n}")
        return registry._REGISTRY["sns"].func(problem)

    monkeypatch.setitem(registry._REGISTRY, "explodes", _info("explodes", explode))  # in this process only
    frame = run_benchmark(sets, [MethodSpec("explodes", "explodes")], tmp_path, repeats=1, progress=False,
                          isolated=False)
    failed = frame[frame["status"] == "failed"]
    assert len(failed) and failed["error"].str.contains("RuntimeError: cannot do n =").all()
    assert (frame.loc[frame["status"] != "failed", "error"] == "").all()
    assert frame["problem_id"].nunique() == 12  # the run went on


def test_solving_in_this_process_gives_the_chunk_workers_numbers(sets, baseline, tmp_path):
    frame = run_benchmark(sets, SPECS, tmp_path, repeats=2, chunk_size=4, isolated=False, progress=False)
    pd.testing.assert_frame_equal(_numbers(frame), _numbers(baseline))


class _Losing:
    """A stand-in chunk worker: the chunk's messages in this process, the worker lost (as
    ``loss`` says) when it reaches one of the calls in ``culprits``, once each."""

    def __init__(self, culprits: dict):
        self.culprits = dict(culprits)
        self.sent = []

    def stream(self, func, args, time_limit):
        self.sent.append([i for i, _ in args[1]])
        for message in func(*args):
            yield message
            if message[0] == "call" and message[1:] in self.culprits:
                raise self.culprits.pop(message[1:])


def test_a_lost_call_is_recorded_alone_and_the_chunk_goes_on(sets, baseline, tmp_path, monkeypatch):
    crash, hang = (5, "sns"), (6, "reference")
    worker = _Losing({crash: WorkerLost("the worker process died (SIGSEGV)", timed_out=False),
                      hang: WorkerLost("killed after 30 s", timed_out=True)})
    monkeypatch.setattr(benchmark, "_isolation", lambda methods: worker)
    with pytest.warns(RuntimeWarning) as warned:
        frame = run_benchmark(sets[1:], SPECS, tmp_path, repeats=2, chunk_size=4, progress=False)
    assert [str(w.message).split(";")[0] for w in warned] == [
        "random problem 5, sns: the worker process died (SIGSEGV)", "random problem 6, reference: killed after 30 s"]
    assert worker.sent == [[0, 1, 2, 3], [4, 5, 6, 7], [5, 6, 7], [6, 7], [8, 9, 10, 11]]  # again from the loss
    calls = frame.drop_duplicates(["problem_id", "method"]).set_index(["problem_id", "method"])
    assert calls.loc[crash, "status"] == "failed" and "SIGSEGV" in calls.loc[crash, "error"]
    assert set(frame.loc[frame["problem_id"] == hang[0], "reference_scale"]) == {0.0}
    assert calls.loc[crash, "repeats"] == 0 and np.isnan(calls.loc[crash, "solve_time"])
    # without its reference a problem has no comparison, but each method's own answer
    lost_reference = calls.loc[6]
    assert not lost_reference["agree"].any() and lost_reference["lex_gap"].isna().all()
    assert set(lost_reference["status"]) <= {"optimal", "scaled", "clipped", "infeasible"}
    expected = _numbers(baseline[baseline["set"] == "random"])
    got = _numbers(frame)
    others = ~(((got["problem_id"] == crash[0]) & (got["method"] == crash[1])) | (got["problem_id"] == hang[0]))
    pd.testing.assert_frame_equal(got[others].reset_index(drop=True), expected[others].reset_index(drop=True))


@pytest.mark.slow
def test_joblib_gives_the_same_numbers(sets, baseline, tmp_path):
    frame = run_benchmark(sets, SPECS, tmp_path, repeats=2, chunk_size=4, executor=with_joblib(2), progress=False)
    pd.testing.assert_frame_equal(_numbers(frame), _numbers(baseline))


@pytest.mark.slow
def test_dask_local_cluster_gives_the_same_numbers(sets, baseline, tmp_path):
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster, Client(cluster) as c:
        frame = run_benchmark(sets, SPECS, tmp_path, repeats=2, chunk_size=4, executor=with_dask(c), progress=False)
    pd.testing.assert_frame_equal(_numbers(frame), _numbers(baseline))


def _info(name, func):
    return registry.MethodInfo(name, func, "direction", True, 1e-9)


class _Clock:
    """The runner's clock in these tests: it moves only when the fake method says it took time,
    so that the repeat rules are tested on exact call times, whatever the machine's load."""

    def __init__(self):
        self.ns = 0

    def perf_counter_ns(self):
        return self.ns


def _fake(status, solve_time, clock):
    """sns's answer to the first random problem, given in ``solve_time`` with ``status``; the
    call takes ``solve_time`` on ``clock``."""
    answer = registry._REGISTRY["sns"].func(make_set("random", 1, 1)[0])
    def method(problem):
        clock.ns += round(solve_time * 1e9)
        return dataclasses.replace(answer, status=status, solve_time=solve_time)
    return method


@pytest.mark.parametrize(("status", "solve_time", "calls"), [
    ("scaled", 1e-5, 5), ("timeout", 1e-5, 1), ("failed", 1e-5, 1), ("scaled", 0.4 * REPEAT_BUDGET, 3),
    ("scaled", 2 * REPEAT_BUDGET, 1)])
def test_timing_repeats_stop_on_failure_and_past_the_budget(sets, monkeypatch, status, solve_time, calls):
    clock = _Clock()
    monkeypatch.setattr(benchmark, "time", clock)
    monkeypatch.setitem(registry._REGISTRY, "fake", _info("fake", _fake(status, solve_time, clock)))
    measured = benchmark.timed_solve(MethodSpec("fake", "fake"), sets[1][0], repeats=5)
    assert measured.repeats == calls and measured.solve_time == solve_time  # 0.4 REPEAT_BUDGET: three calls
    assert measured.call_time == pytest.approx(solve_time) and measured.solution.status == status


def test_the_cut_stacks_come_from_the_method_or_are_solved_again(sets):
    problem = next(p for p in sets[1] if p.levels > 2)
    own = benchmark.measure(MethodSpec("sns", "sns"), problem, 1)
    again = benchmark.measure(MethodSpec("tp-clip", "tp-clip"), problem, 1)
    assert own.cut.shape == again.cut.shape == (problem.levels - 1, problem.n)
    np.testing.assert_array_equal(own.cut, own.solution.level_qdd[:-1])
    for k in range(problem.levels - 1):
        cut = benchmark._truncated(problem, k + 1)
        np.testing.assert_array_equal(again.cut[k], MethodSpec("tp-clip", "tp-clip")(cut).qdd)


def test_without_rows_agree_rows_is_agree_and_the_rows_use_nan(baseline):
    assert baseline["agree_rows"].equals(baseline["agree"]) and baseline["agree"].any()
    assert baseline["row_use"].isna().all()


def test_agree_rows_holds_every_method_against_the_reference_on_the_rows(tmp_path):
    torque = make_set("lwr-torque", 12, 0)
    specs = [MethodSpec("sns", "sns"), MethodSpec("qp-cascade[quadprog]", "qp-cascade", {"backend": "quadprog"})]
    frame = run_benchmark([torque], specs, tmp_path, repeats=1, isolated=False, progress=False)
    robot = LWR4()
    for i, problem in enumerate(torque):
        on_rows = REFERENCE(problem)
        compared = range(comparable_levels(problem, on_rows))
        for method in ("sns", "qp-cascade[quadprog]"):
            mine = frame[(frame["problem_id"] == i) & (frame["method"] == method)].sort_values("level")
            qdd = np.array(mine["qdd"].iloc[0])
            expected = all(abs(mine["scale"].iloc[k] - on_rows.scales[k]) <= AGREE_TOL
                           and abs(task_error(t, qdd) - task_error(t, on_rows.qdd))
                           <= AGREE_TOL * (1 + np.linalg.norm(t.xdd) + np.linalg.norm(t.drift))
                           for k, t in zip(compared, problem.tasks))
            assert set(mine["agree_rows"]) == {expected}, (i, method)
            tau = robot.mass_matrix(problem.meta["q"]) @ qdd + robot.nonlinear_effects(problem.meta["q"],
                                                                                       problem.meta["qdot"])
            np.testing.assert_allclose(mine["row_use"], np.max(np.abs(tau) / robot.torque_limits), rtol=1e-12)
    calls = frame.drop_duplicates(["problem_id", "method"]).set_index(["method", "problem_id"])
    qp, sns = calls.loc["qp-cascade[quadprog]"], calls.loc["sns"]
    assert qp["agree_rows"].equals(qp["agree"]) and qp["agree"].all()
    # sns agrees with the reference on its inner box everywhere, with the one on the rows on 10 of 12
    assert sns["agree"].all() and sns["agree_rows"].sum() == 10
