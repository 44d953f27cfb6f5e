"""``bench`` (benchmark/bench.py): the orders of its calls and the shape of its tables, on a few
problems; the speed it measures is never asserted (docs/speed.md)."""

from __future__ import annotations

import numpy as np
import pytest

from sns_vs_qp.benchmark.bench import (
    CALL_TARGETS,
    CALLS,
    LOOP_N,
    LOOP_ORDERS,
    LOOP_SPECS,
    LOOP_TARGETS,
    SOLVER_CALLS,
    WARM_SPECS,
    back_to_back_order,
    call_ratios,
    interleaved_order,
    interleaved_times,
    loop_sets,
    loop_table,
    memory_pass,
    run_problems,
    solve_times,
    warm_table,
)
from sns_vs_qp.benchmark.specs import MethodSpec
from sns_vs_qp.cli import main
from sns_vs_qp.problem_sets import make_set

A, B = MethodSpec("a", "tp-scaled"), MethodSpec("b", "tp-clip")
FAST, DAQP = (spec.label for spec in LOOP_SPECS)


def test_the_orders_of_the_calls():
    assert interleaved_order(["p", "q"], [A, B], 2) == [(A, "p"), (B, "p"), (A, "p"), (B, "p"), (A, "q"), (B, "q"),
                                                       (A, "q"), (B, "q")]
    assert back_to_back_order(["p", "q"], [A, B], 2) == [(A, "p"), (A, "q"), (B, "p"), (B, "q"), (A, "p"), (A, "q"),
                                                         (B, "p"), (B, "q")]


def test_a_memory_pass_reads_and_writes_its_array_each_time():
    touch = memory_pass(64)
    assert touch().shape == (8,)
    np.testing.assert_array_equal(touch(), np.full(8, 2.0))


def test_solve_times_make_every_call_with_the_pass_before_each():
    problems = make_set("random", 3, 0)
    passes = []
    times = solve_times(back_to_back_order(problems, [A, B], 2), lambda: passes.append(1))
    assert list(times) == ["a", "b"] and [len(t) for t in times.values()] == [6, 6] and len(passes) == 12
    assert all(t > 0 for ts in times.values() for t in ts)
    assert [len(t) for t in interleaved_times(problems, [A, B], 3).values()] == [9, 9]


def test_the_loop_sets_are_the_lwr_problems_and_the_sweeps_stacks():
    sets = loop_sets(2, 0)
    assert list(sets) == ["lwr [3, 1]", *(f"n = {n}" for n in LOOP_N)] and set(LOOP_TARGETS) <= set(sets)
    assert [len(s) for s in sets.values()] == [2] * 4
    assert [s[0].n for s in sets.values()] == [7, *LOOP_N]
    assert sets["n = 14"][1].name == make_set("sweep", 2, 0, n=14)[1].name


def test_the_whole_call_table_has_the_solvers_row_and_met_says_ratio_within_target():
    calls = call_ratios(count=2, rounds=1)
    assert list(calls["call"]) == [*CALLS, *(spec.label for spec in SOLVER_CALLS)]
    assert CALL_TARGETS["Solver sns-fast"] == 0.4
    targeted = calls[calls["call"].isin(list(CALL_TARGETS))]
    np.testing.assert_array_equal(targeted["target"], [CALL_TARGETS[c] for c in targeted["call"]])
    assert np.all(np.isfinite(calls["ratio"])) and np.all(calls["ratio"] > 0) and calls["ratio"].iloc[0] == 1.0
    assert list(targeted["met"]) == ["yes" if r <= t else "no" for r, t in zip(targeted["ratio"], targeted["target"])]


def test_the_run_problems_are_the_first_samples_of_the_warm_run():
    problems = run_problems(3)
    assert len(problems) == 3 and [p.sizes for p in problems] == [(3, 1)] * 3
    assert not np.array_equal(problems[0].tasks[0].J, problems[2].tasks[0].J)


def test_the_warm_table_compares_warm_and_cold_solvers():
    warm = warm_table(count=3, rounds=1)
    assert list(warm["method"]) == [spec.label for spec in WARM_SPECS]
    for name in ("call", "solve_time"):
        ratio = warm[f"warm / cold {name}"]
        assert np.all(np.isfinite(ratio)) and np.all(ratio > 0)
        np.testing.assert_allclose(ratio, warm[f"warm {name}"] / warm[f"cold {name}"])
    assert list(warm["met"]) == ["yes" if w < c else "no" for w, c in zip(warm["warm call"], warm["cold call"])]
    assert np.all((warm["cold retries"] >= 0) & (warm["cold retries"] <= 3))


@pytest.fixture(scope="module")
def table():
    return loop_table(count=2, rounds=1)


def test_the_loop_table_has_a_row_per_set_and_order(table):
    assert list(table["set"]) == [s for s in ["lwr [3, 1]", *(f"n = {n}" for n in LOOP_N)] for _ in LOOP_ORDERS]
    assert list(table["order"]) == list(LOOP_ORDERS) * (1 + len(LOOP_N))
    assert list(table.columns) == ["set", "order", *(f"{m} {k}" for m in (FAST, DAQP) for k in ("median", "p99.9",
                                   "max")), f"{FAST} / {DAQP}", "target", "met"]
    for m in (FAST, DAQP):
        assert np.all(table[f"{m} median"] > 0)
        assert np.all(table[f"{m} median"] <= table[f"{m} p99.9"]) and np.all(table[f"{m} p99.9"] <= table[f"{m} max"])
    ratio = table[f"{FAST} / {DAQP}"]
    assert np.all(np.isfinite(ratio)) and np.all(ratio > 0)
    np.testing.assert_allclose(ratio, table[f"{FAST} median"] / table[f"{DAQP} median"])


def test_the_loop_tables_targets_are_the_interleaved_ones_and_met_says_ratio_within(table):
    targeted = table[table["target"].notna()]
    assert list(zip(targeted["set"], targeted["order"])) == [(s, "interleaved") for s in LOOP_TARGETS]
    np.testing.assert_array_equal(targeted["target"], list(LOOP_TARGETS.values()))
    assert list(targeted["met"]) == ["yes" if r <= t else "no" for r, t in zip(targeted[f"{FAST} / {DAQP}"],
                                                                              targeted["target"])]
    assert set(table[table["target"].isna()]["met"]) == {"-"}


def test_cli_bench_prints_its_tables(capsys):
    assert main(["bench", "--count", "2", "--rounds", "1"]) == 0
    out = capsys.readouterr().out
    assert "whole calls, lwr [3, 1], as multiples of np.linalg.pinv(J_1): 2 problems x 1 rounds" in out
    assert "own solve times [us] in a loop, sns-fast against daqp-hier: 2 problems x 1 rounds" in out
    assert out.count("interleaved, 4 MB between") == 1 + len(LOOP_N)
    assert "Solver sns-fast" in out and "warm against cold starts through a Solver [us]" in out
