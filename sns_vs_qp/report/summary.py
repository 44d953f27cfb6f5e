"""Numbers from the results: the summary tables of the report (no presentation here)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..tolerances import AGREE_TOL
from .shgeom import shifted_geometric_mean

FAILED = ("failed", "timeout")


def per_problem(results: pd.DataFrame) -> pd.DataFrame:
    """One row per (set, problem, method): the problem-level columns, and
    ``priority_kept`` true when every level kept it."""
    keys = ["set", "problem_id", "method"]
    first = results.groupby(keys, sort=False).first().reset_index()
    first["priority_kept"] = results.groupby(keys, sort=False)["priority_kept"].all().to_numpy()
    return first


def method_summary(results: pd.DataFrame) -> pd.DataFrame:
    """Per method: success, agreement with the reference, scale gaps, priority, box, times.

    Columns: ``problems``, ``success_rate`` (status not failed/timeout), ``agree_rate``,
    ``suboptimal_rate`` (lexicographic scale gap below -AGREE_TOL), ``above_reference_rate``
    (gap above +AGREE_TOL: the reference would be wrong), ``priority_kept_rate``,
    ``max_box_violation``, ``median_us``, ``p90_us``, ``p99_us``, ``shgeom_ratio`` (shifted
    geometric mean of the solve time over that of the fastest method).
    """
    problems = per_problem(results)
    rows = []
    for method, group in problems.groupby("method", sort=False):
        ok = ~group["status"].isin(FAILED)
        times = group.loc[ok, "solve_time"].to_numpy(dtype=float)
        rows.append(
            {
                "method": method,
                "problems": len(group),
                "success_rate": ok.mean(),
                "agree_rate": group["agree"].mean(),
                "suboptimal_rate": (group["lex_gap"] < -AGREE_TOL).mean(),
                "above_reference_rate": (group["lex_gap"] > AGREE_TOL).mean(),
                "priority_kept_rate": group["priority_kept"].mean(),
                "max_box_violation": group["box_violation"].max(),
                "median_us": np.median(times) * 1e6 if times.size else np.nan,
                "p90_us": np.percentile(times, 90) * 1e6 if times.size else np.nan,
                "p99_us": np.percentile(times, 99) * 1e6 if times.size else np.nan,
                "shgeom": shifted_geometric_mean(times),
            }
        )
    table = pd.DataFrame(rows)
    table["shgeom_ratio"] = table["shgeom"] / table["shgeom"].min()
    return table.drop(columns="shgeom")


def scale_gap_summary(results: pd.DataFrame) -> pd.DataFrame:
    """Per method and level: rate of a scale gap beyond AGREE_TOL, mean and max |gap|."""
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
    bad = problems[(problems["lex_gap"].abs() > AGREE_TOL) | problems["status"].isin(FAILED)]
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


def speed_ratios(table: pd.DataFrame, baseline: str = "sns-fast") -> pd.DataFrame:
    """Median and p99 solve time of each method over ``baseline``'s, from :func:`method_summary`
    (empty when the baseline did not run). ``python -m sns_vs_qp bench`` measures the same
    ratios with the methods interleaved."""
    if baseline not in set(table["method"]):
        return pd.DataFrame()
    base = table.set_index("method").loc[baseline]
    return pd.DataFrame(
        {
            "method": table["method"],
            "median_us": table["median_us"],
            f"median / {baseline}": table["median_us"] / base["median_us"],
            "p99_us": table["p99_us"],
            f"p99 / {baseline}": table["p99_us"] / base["p99_us"],
        }
    )
