"""The report's numbers on hand-made inputs (report/shgeom.py, summary.py, sweep_summary.py):
the shifted geometric mean, sns-optimal's shortfalls, the verdict's rule (docs/sweep.md),
fitted exponents, crossovers, and a point cut by a time limit marked and left out of the fit."""

import numpy as np
import pandas as pd
import pytest

from sns_vs_qp.report import summary, sweep_summary
from sns_vs_qp.report.shgeom import shifted_geometric_mean
from sns_vs_qp.report.summary import shortfalls


def test_the_shifted_geometric_mean_is_that_of_the_shifted_values_less_the_shift():
    assert np.isclose(shifted_geometric_mean([1e-5, 1e-5], shift=0.0), 1e-5)
    v = [1e-6, 1e-4]
    assert np.isclose(shifted_geometric_mean(v, shift=1e-5), np.sqrt(1.1e-5 * 1.1e-4) - 1e-5)
    assert np.isnan(shifted_geometric_mean([np.nan]))


def test_shortfalls_name_the_deciding_level_and_its_kind():
    def rows(pid, scales, refs, lex_gap, lex_level):
        return [{"set": "random", "problem_id": pid, "method": "sns-optimal", "level": k, "scale": s,
                 "reference_scale": r, "lex_gap": lex_gap, "lex_level": lex_level, "iterations": 7.0,
                 "status": "scaled", "priority_kept": True, "honest": True,
                 "honesty_clause": ""} for k, (s, r) in enumerate(zip(scales, refs))]

    results = pd.DataFrame(rows(0, [1.0, 0.5], [1.0, 0.5], 0.0, -1) + rows(1, [0.0, 1.0], [0.4, 1.0], -0.4, 0)
                           + rows(2, [1.0, 0.3], [1.0, 0.31], -0.01, 1) + rows(3, [0.9], [0.8], 0.1, 0))
    short = shortfalls(results)
    assert short["problem_id"].tolist() == [1, 2] and short["level"].tolist() == [0, 1]
    assert short["kind"].tolist() == ["not executed", "below"]
    np.testing.assert_allclose(short["reference_scale"], [0.4, 0.31])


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


def test_the_verdict_gives_up_at_most_agreement_slack_of_agreement_for_speed():
    problems = range(200)
    frame = _frame({
        "agreeing": [(0.8e-3, True, True, "optimal") for i in problems],
        "close-fast": [(0.2e-3, True, i > 0, "optimal") for i in problems],  # agreement 0.995
        "far-fastest": [(0.1e-3, True, i > 5, "optimal") for i in problems],  # 0.97
        "close-slower": [(0.5e-3, True, i > 0, "optimal") for i in problems],
    })
    assert summary.AGREEMENT_SLACK == 0.01
    table = summary.verdict(frame).set_index("method")
    assert table["rank"].to_dict() == {"close-fast": 1, "close-slower": 2, "agreeing": 3, "far-fastest": 4}


def test_on_a_set_with_rows_the_verdict_ranks_by_agreement_on_the_rows():
    ten = range(10)
    frame = _frame({"box-only": [(0.1e-3, True, True, "scaled") for i in ten],
                    "qp": [(0.8e-3, True, True, "optimal") for i in ten]}, "rows")
    frame["agree_rows"] = [i < 5 for i in ten] + [True] * 10  # the inner box costs scale on half
    table = summary.verdict(frame).set_index("method")
    assert table["rank"].to_dict() == {"qp": 1, "box-only": 2}
    assert table["agree_rate"].to_dict() == {"qp": 1.0, "box-only": 0.5}
    # results without the column (an older run, or a sweep's rows beside a run's) rank by agree
    assert summary.verdict(frame.drop(columns="agree_rows")).set_index("method")["rank"].to_dict() == {
        "box-only": 1, "qp": 2}
    older = pd.concat([frame.drop(columns="agree_rows").assign(set="old"), frame], ignore_index=True)
    table = summary.verdict(older).set_index(["group", "method"])
    assert table["rank"].to_dict() == {("old", "box-only"): 1, ("old", "qp"): 2, ("rows", "qp"): 1,
                                       ("rows", "box-only"): 2}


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
