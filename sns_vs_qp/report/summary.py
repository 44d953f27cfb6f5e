"""Numbers from the results: the summary tables of the report (no presentation here)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..solution import NO_COMMAND
from ..tolerances import AGREE_TOL
from .shgeom import shifted_geometric_mean


def per_problem(results: pd.DataFrame) -> pd.DataFrame:
    """One row per (set, problem, method): the problem-level columns, ``priority_kept`` and
    ``honest`` true when every level kept it, ``honesty_clause`` the first level's failed
    clause ('' when honest)."""
    keys = ["set", "problem_id", "method"]
    grouped = results.groupby(keys, sort=False)
    first = results.drop_duplicates(keys).reset_index(drop=True)
    first["priority_kept"] = grouped["priority_kept"].all().to_numpy()
    first["honest"] = grouped["honest"].all().to_numpy()
    failed = results[results["honesty_clause"] != ""].drop_duplicates(keys).set_index(keys)["honesty_clause"]
    first["honesty_clause"] = failed.reindex(pd.MultiIndex.from_frame(first[keys]), fill_value="").to_numpy()
    return first


def solve_times(problems: pd.DataFrame, method: str, like: str | None = None) -> np.ndarray:
    """The solve times of ``method``'s answered calls among :func:`per_problem`'s rows, on the
    problems ``like`` ran when given (every problem, or the first of each set a run's subset
    gives it: docs/benchmark.md)."""
    calls = problems[(problems["method"] == method) & ~problems["status"].isin(NO_COMMAND)]
    if like is not None:
        ran = pd.MultiIndex.from_frame(problems.loc[problems["method"] == like, ["set", "problem_id"]])
        calls = calls[pd.MultiIndex.from_frame(calls[["set", "problem_id"]]).isin(ran)]
    return calls["solve_time"].to_numpy(dtype=float)


def _median_p99_us(times: np.ndarray) -> tuple[float, float]:
    """Median and 99th percentile of ``times`` [s] in microseconds (NaN when empty)."""
    return (np.median(times) * 1e6, np.percentile(times, 99) * 1e6) if times.size else (np.nan, np.nan)


def method_summary(results: pd.DataFrame) -> pd.DataFrame:
    """Per method: success, agreement with the reference, scale gaps, priority, box, times.

    Columns: ``problems`` (those the method ran), ``success_rate`` (status not failed/timeout),
    ``honest_rate`` (every level honest: docs/honesty.md), ``agree_rate``, ``suboptimal_rate``
    (lexicographic scale gap below -AGREE_TOL), ``above_reference_rate`` (gap above +AGREE_TOL:
    the reference would be wrong), ``priority_kept_rate``, ``max_box_violation``, ``median_us``, ``p90_us``,
    ``p99_us`` (the method's own solve time), ``call_median_us``, ``call_p99_us`` (the whole
    call), ``shgeom_ratio`` (shifted geometric mean of the solve time over that of the fastest
    method on the same problems: :func:`solve_times`).
    """
    problems = per_problem(results)
    rows = []
    for method, group in problems.groupby("method", sort=False):
        ok = ~group["status"].isin(NO_COMMAND)
        times = group.loc[ok, "solve_time"].to_numpy(dtype=float)
        calls = group.loc[ok, "call_time"].to_numpy(dtype=float)
        median, p99 = _median_p99_us(times)
        rows.append(
            {
                "method": method,
                "problems": len(group),
                "success_rate": ok.mean(),
                "honest_rate": group["honest"].mean(),
                "agree_rate": group["agree"].mean(),
                "suboptimal_rate": (group["lex_gap"] < -AGREE_TOL).mean(),
                "above_reference_rate": (group["lex_gap"] > AGREE_TOL).mean(),
                "priority_kept_rate": group["priority_kept"].mean(),
                "max_box_violation": group["box_violation"].max(),
                "median_us": median,
                "p90_us": np.percentile(times, 90) * 1e6 if times.size else np.nan,
                "p99_us": p99,
                "call_median_us": np.median(calls) * 1e6 if calls.size else np.nan,
                "call_p99_us": np.percentile(calls, 99) * 1e6 if calls.size else np.nan,
                "shgeom": shifted_geometric_mean(times),
            }
        )
    table = pd.DataFrame(rows)
    fastest = table.loc[table["shgeom"].idxmin(), "method"] if table["shgeom"].notna().any() else None
    table["shgeom_ratio"] = [np.nan if fastest is None else
                             shgeom / shifted_geometric_mean(solve_times(problems, fastest, like=method))
                             for method, shgeom in zip(table["method"], table["shgeom"])]
    return table.drop(columns="shgeom")


def scale_gap_summary(results: pd.DataFrame) -> pd.DataFrame:
    """Per method and level: rate of a scale gap beyond AGREE_TOL, mean and max ``|gap|``."""
    gap = results.assign(abs_gap=results["scale_gap"].abs())
    grouped = gap.groupby(["method", "level"], sort=False)
    return pd.DataFrame(
        {
            "gap_rate": grouped["abs_gap"].apply(lambda g: (g > AGREE_TOL).mean()),
            "mean_abs_gap": grouped["abs_gap"].mean(),
            "max_abs_gap": grouped["abs_gap"].max(),
        }
    ).reset_index()


def disagreements(results: pd.DataFrame, limit: int = 20) -> pd.DataFrame:
    """The worst cases: problems where a method's lexicographic gap is largest in size."""
    problems = per_problem(results)
    bad = problems[(problems["lex_gap"].abs() > AGREE_TOL) | problems["status"].isin(NO_COMMAND)]
    bad = bad.assign(size=bad["lex_gap"].abs()).sort_values("size", ascending=False, kind="stable")
    return bad.head(limit)[["set", "problem_id", "problem", "method", "status", "lex_gap", "lex_level"]]


def shortfalls(results: pd.DataFrame, method: str = "sns-optimal") -> pd.DataFrame:
    """The problems where ``method`` ends below the reference (lexicographic gap under
    -AGREE_TOL): the deciding level, both scales there, the passes the method made, and
    ``kind``: ``"not executed"`` (scale 0 where the reference executes the level) or
    ``"below"`` (executed at a smaller scale)."""
    problems = per_problem(results)
    short = problems[(problems["method"] == method) & (problems["lex_gap"] < -AGREE_TOL)]
    levels = results[results["method"] == method].set_index(["set", "problem_id", "level"])
    at = levels.loc[list(zip(short["set"], short["problem_id"], short["lex_level"]))]
    return pd.DataFrame({
        "set": short["set"].to_numpy(),
        "problem_id": short["problem_id"].to_numpy(),
        "level": short["lex_level"].to_numpy(),
        "scale": at["scale"].to_numpy(),
        "reference_scale": at["reference_scale"].to_numpy(),
        "passes": at["iterations"].to_numpy(),
        "kind": np.where(at["scale"].to_numpy() == 0.0, "not executed", "below"),
    })


def speed_ratios(results: pd.DataFrame, baseline: str = "sns-fast") -> pd.DataFrame:
    """Median and p99 solve time of each method (as in :func:`method_summary`) over
    ``baseline``'s on the same problems (:func:`solve_times`); empty when the baseline did
    not run. ``python -m sns_vs_qp bench`` measures the same ratios with the methods interleaved."""
    problems = per_problem(results)
    if baseline not in set(problems["method"]):
        return pd.DataFrame()
    rows = []
    for method in dict.fromkeys(problems["method"]):
        median, p99 = _median_p99_us(solve_times(problems, method))
        base_median, base_p99 = _median_p99_us(solve_times(problems, baseline, like=method))
        rows.append({"method": method, "median_us": median, f"median / {baseline}": median / base_median,
                     "p99_us": p99, f"p99 / {baseline}": p99 / base_p99})
    return pd.DataFrame(rows)


def honesty_counts(results: pd.DataFrame) -> pd.DataFrame:
    """Per method and set: the problems, and how many have a level that is not honest, by
    the clause that failed (docs/honesty.md); every failure counted, none hidden."""
    problems = per_problem(results)
    table = pd.crosstab([problems["method"], problems["set"]], problems["honesty_clause"])
    table = table.rename(columns={"": "honest"})
    table.insert(0, "problems", table.sum(axis=1))
    order = list(dict.fromkeys(problems["method"]))
    return table.reindex(order, level=0).reset_index()


def dishonest_cases(results: pd.DataFrame, limit: int = 20) -> pd.DataFrame:
    """The levels that are not honest, the largest excess over their bound first: the set,
    problem, method, level, the clause that failed, what it measured and its bound."""
    bad = results[~results["honest"]]
    bad = bad.assign(excess=bad["honesty_value"] / bad["honesty_bound"])
    bad = bad.sort_values("excess", ascending=False, kind="stable").head(limit)
    return bad[["set", "problem_id", "problem", "method", "status", "level", "honesty_clause", "honesty_value",
                "honesty_bound"]]


def errors_by_level(results: pd.DataFrame) -> pd.DataFrame:
    """Per method and level, the two axes the families aim at: the task error
    ``|J_k qdd + drift_k - xdd_k|`` (what the least-squares hierarchies make smallest) and the
    direction error (the angle between achieved and desired task acceleration, what the
    scaling methods keep at 0), medians and p90 over the problems the method answered."""
    rows = results[~results["status"].isin(NO_COMMAND)]
    grouped = rows.groupby(["method", "level"], sort=False)
    table = pd.DataFrame({
        "problems": grouped.size(),
        "median_task_error": grouped["task_error"].median(),
        "p90_task_error": grouped["task_error"].quantile(0.9),
        "median_direction_error": grouped["direction_error"].median(),
        "p90_direction_error": grouped["direction_error"].quantile(0.9),
    }).reset_index()
    table["level"] += 1
    return table


#: The verdict's control period [s]: a 1 kHz loop; a method fits it when the 99th percentile
#: (:data:`VERDICT_PERCENTILE`) of its whole calls is within it (docs/sweep.md).
PERIOD = 1e-3
#: The percentile of a method's whole calls that must be within :data:`PERIOD`.
VERDICT_PERCENTILE = 99
#: The agreement a method may give up for speed: among the most honest methods that fit, those
#: within this share of problems of the best agreement are ranked by speed alone. One problem in
#: a hundred: ties that round-off decides at the reference's tolerance move agreement by less.
AGREEMENT_SLACK = 0.01


def size_text(n: pd.Series) -> str:
    """The size of a group of problems: ``n = 7``, or ``n 3-12`` when they differ."""
    low, high = int(n.min()), int(n.max())
    return f"n = {low}" if low == high else f"n {low}-{high}"


def verdict(results: pd.DataFrame, period: float = PERIOD) -> pd.DataFrame:
    """"Which method for my loop": per group and method, whether the whole call
    (``call_time``) fits ``period`` at the 99th percentile over the group's problems, with
    the rates the rule ranks by (docs/sweep.md).

    A group is a ``group`` and a ``size`` (columns the results may have: a sweep's point is
    its source and its n); where they are missing, the set and :func:`size_text` of its n.
    Columns: ``group``, ``size``, ``method``, ``problems``, ``failed`` (calls failed or timed
    out), ``call_p99_us`` (over the answered calls), ``fits`` (no call failed and
    ``call_p99_us`` within the period), ``honest_rate``, ``agree_rate`` (the runner's
    ``agree_rows``: on a set with rows, agreement with the reference on the rows, what the user
    gets, also for a method that solved the inner box; ``agree`` for results without it),
    ``priority_kept_rate``, and ``rank``: the order of the rule among the methods that fit
    (1 = the pick; 0 for a method that does not fit). The rule: the most honest; among them,
    the fastest (smallest ``call_p99_us``) of those within :data:`AGREEMENT_SLACK` of the best
    agreement, then the others by agreement and speed. Groups are in the order of the
    results, each group's fitting methods first in the rule's order.
    """
    problems = per_problem(results)
    sizes = problems.groupby("set", sort=False)["n"].agg(size_text)
    fallback = {"group": problems["set"], "size": problems["set"].map(sizes)}
    problems = problems.assign(**{key: problems[key].astype(object).where(problems[key].notna(), value)
                                  if key in problems.columns else value for key, value in fallback.items()})
    agreement = problems["agree"]
    if "agree_rows" in problems.columns:  # NaN in the rows of a run without the column
        agreement = problems["agree_rows"].where(problems["agree_rows"].notna(), agreement)
    problems = problems.assign(agreement=agreement.astype(bool))
    rows = []
    for (group, size), members in problems.groupby(["group", "size"], sort=False):
        for method, calls in members.groupby("method", sort=False):
            answered = ~calls["status"].isin(NO_COMMAND)
            times = calls.loc[answered, "call_time"].to_numpy(dtype=float)
            p99 = float(np.percentile(times, VERDICT_PERCENTILE)) if times.size else np.nan
            rows.append({
                "group": group, "size": size, "method": method, "problems": len(calls),
                "failed": int((~answered).sum()), "call_p99_us": p99 * 1e6,
                "fits": bool(answered.all() and p99 <= period),
                "honest_rate": calls["honest"].mean(), "agree_rate": calls["agreement"].mean(),
                "priority_kept_rate": calls["priority_kept"].mean(),
            })
    table = pd.DataFrame(rows, columns=["group", "size", "method", "problems", "failed", "call_p99_us", "fits",
                                        "honest_rate", "agree_rate", "priority_kept_rate"])
    keys = list(zip(table["group"], table["size"]))
    order = {key: i for i, key in enumerate(dict.fromkeys(keys))}
    table = table.assign(order=[order[key] for key in keys], late=~table["fits"], honest=-table["honest_rate"])
    candidates = table[table["fits"]]
    most_honest = candidates.groupby("order")["honest_rate"].transform("max")
    best = candidates[candidates["honest_rate"] == most_honest].groupby("order")["agree_rate"].max()
    close = table["agree_rate"].to_numpy() >= table["order"].map(best).to_numpy() - AGREEMENT_SLACK
    table = table.assign(far=~close, agreeing=np.where(close, 0.0, -table["agree_rate"]))
    table = table.sort_values(["order", "late", "honest", "far", "agreeing", "call_p99_us"], kind="stable")
    table["rank"] = np.where(table["fits"], table.groupby("order")["fits"].cumsum(), 0)
    return table.drop(columns=["order", "late", "honest", "far", "agreeing"]).reset_index(drop=True)


def verdict_picks(table: pd.DataFrame) -> pd.DataFrame:
    """One row per group of :func:`verdict`: its pick (rank 1; '' when no method fits) and
    the other methods that fit, in the rule's order."""
    rows = []
    for (group, _), members in table.groupby(["group", "size"], sort=False):
        fitting = members[members["fits"]]
        pick = fitting.iloc[0] if len(fitting) else None
        rows.append({
            "group": group, "size": members["size"].iloc[0],
            "pick": "" if pick is None else pick["method"],
            "call_p99_us": np.nan if pick is None else pick["call_p99_us"],
            "honest_rate": np.nan if pick is None else pick["honest_rate"],
            "agree_rate": np.nan if pick is None else pick["agree_rate"],
            "priority_kept_rate": np.nan if pick is None else pick["priority_kept_rate"],
            "also_fit": ", ".join(fitting["method"].iloc[1:]),
        })
    return pd.DataFrame(rows)
