"""Numbers of the sweep's section (docs/sweep.md): per point of the grid and method, the
medians, the fitted exponents of time against n, the crossovers of two methods, the priority
kept against the number of levels. No presentation here (report/sweep.py)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..solution import NO_COMMAND
from ..tolerances import AGREE_TOL
from .summary import per_problem

#: The keys of a curve's point: a source, an axis, the value on it; and the method.
CURVE_KEYS = ["source", "axis", "value", "method"]


def points_frame(points: list[dict]) -> pd.DataFrame:
    """The grid's points (run.json ``sweep.points``) by label: source, axis, value."""
    return pd.DataFrame([{"set": p["label"], "source": p["source"], "axis": p["axis"], "value": p["value"]}
                         for p in points])


def curves(results: pd.DataFrame, points: list[dict]) -> pd.DataFrame:
    """One row per source, axis, value and method (the points of one value pooled: the
    subset of the slow methods is a point of its own on the same problems), sorted by source,
    axis, value and method. Columns: ``n`` (the median number of joints), ``problems``,
    ``median_us`` (own solve time), ``call_median_us``, ``call_p99_us`` (whole call), ``cut``
    (a call lost to the runner's time limit, :func:`cut_calls`: the medians are of the other
    problems, not fitted), ``agree_rate``, ``priority_kept_rate``, ``honest_rate``,
    ``mean_abs_lex_gap`` (over the comparable problems), ``suboptimal_rate`` (lexicographic gap
    below -AGREE_TOL)."""
    problems = per_problem(results).merge(points_frame(points), on="set", how="inner")
    rows = []
    for key, group in problems.groupby(CURVE_KEYS, sort=False, dropna=False):
        ok = group[~group["status"].isin(NO_COMMAND)]
        times, calls = ok["solve_time"].to_numpy(dtype=float), ok["call_time"].to_numpy(dtype=float)
        rows.append({
            **dict(zip(CURVE_KEYS, key)),
            "n": float(group["n"].median()),
            "problems": len(group),
            "median_us": np.median(times) * 1e6 if times.size else np.nan,
            "call_median_us": np.median(calls) * 1e6 if calls.size else np.nan,
            "call_p99_us": np.percentile(calls, 99) * 1e6 if calls.size else np.nan,
            "cut": bool(cut_calls(group).any()),
            "agree_rate": group["agree"].mean(),
            "priority_kept_rate": group["priority_kept"].mean(),
            "honest_rate": group["honest"].mean(),
            "mean_abs_lex_gap": group["lex_gap"].abs().mean(),
            "suboptimal_rate": (group["lex_gap"] < -AGREE_TOL).mean(),
        })
    table = pd.DataFrame(rows)
    return table.sort_values(["source", "axis", "value", "method"], kind="stable").reset_index(drop=True)


def cut_calls(problems: pd.DataFrame) -> pd.Series:
    """Which calls were cut by the runner's time limit: status ``timeout`` and no timed call
    (``repeats`` 0: the call was lost with its worker). A solver's own time limit is its
    answer (status ``timeout`` with its time measured), not a cut."""
    return (problems["status"] == "timeout") & (problems["repeats"] == 0)


def fitted_exponent(n, times) -> float:
    """The exponent p of ``t = c n^p`` fitted by least squares on ``log t`` against ``log n``
    over the finite positive times; NaN with fewer than two distinct n."""
    n, t = np.asarray(n, dtype=float), np.asarray(times, dtype=float)
    keep = np.isfinite(t) & (t > 0) & np.isfinite(n) & (n > 0)
    if len(np.unique(n[keep])) < 2:
        return float("nan")
    return float(np.polyfit(np.log(n[keep]), np.log(t[keep]), 1)[0])


def exponents(table: pd.DataFrame) -> pd.DataFrame:
    """Per source and method of the n axis of :func:`curves`: the fitted exponent of the median
    own time over the points not cut, the n range fitted and the points left out (cut)."""
    rows = []
    along = table[table["axis"] == "n"]
    for (source, method), group in along.groupby(["source", "method"], sort=False):
        kept = group[~group["cut"]]
        rows.append({"source": source, "method": method, "exponent": fitted_exponent(kept["n"], kept["median_us"]),
                     "n_fitted": ", ".join(f"{n:g}" for n in sorted(kept["n"])),
                     "cut": ", ".join(f"{n:g}" for n in sorted(group.loc[group["cut"], "n"]))})
    return pd.DataFrame(rows, columns=["source", "method", "exponent", "n_fitted", "cut"])


def crossovers(n, first, second) -> list[float]:
    """The n where two time curves (medians at increasing ``n``) cross: where
    ``log(first / second)`` changes sign between two neighbours, interpolated linearly in
    ``log n`` (an n where they are equal counts once)."""
    n, ratio = np.asarray(n, dtype=float), np.log(np.asarray(first, dtype=float) / np.asarray(second, dtype=float))
    out = []
    for k in range(len(n) - 1):
        a, b = ratio[k], ratio[k + 1]
        if not (np.isfinite(a) and np.isfinite(b)):
            continue
        if a == 0.0:
            out.append(float(n[k]))
        elif a * b < 0.0:
            x = np.log(n[k]) + (np.log(n[k + 1]) - np.log(n[k])) * a / (a - b)
            out.append(float(np.exp(x)))
    if len(n) and ratio[-1] == 0.0:
        out.append(float(n[-1]))
    return out


def ratio_table(table: pd.DataFrame, first: str, second: str) -> pd.DataFrame:
    """Per source and n of the n axis: the median own times of ``first`` and ``second`` and
    their ratio (points where either was cut left out)."""
    along = table[(table["axis"] == "n") & ~table["cut"]]
    wide = along.pivot_table(index=["source", "n"], columns="method", values="median_us", sort=False)
    if first not in wide.columns or second not in wide.columns:
        return pd.DataFrame(columns=["source", "n", f"{first}_us", f"{second}_us", "ratio"])
    out = wide[[first, second]].dropna().reset_index().sort_values(["source", "n"], kind="stable")
    out.columns = ["source", "n", f"{first}_us", f"{second}_us"]
    out["ratio"] = out[f"{first}_us"] / out[f"{second}_us"]
    return out


def crossover_table(table: pd.DataFrame, first: str, second: str) -> pd.DataFrame:
    """Per source: the n where the median own times of ``first`` and ``second`` cross."""
    ratios = ratio_table(table, first, second)
    rows = [{"source": source, "crossovers": crossovers(g["n"], g[f"{first}_us"], g[f"{second}_us"]),
             "n_range": f"{g['n'].min():g}-{g['n'].max():g}"} for source, g in ratios.groupby("source", sort=False)]
    return pd.DataFrame(rows, columns=["source", "crossovers", "n_range"])


def priority_by_levels(results: pd.DataFrame, points: list[dict], source: str = "random stacks") -> pd.DataFrame:
    """Per method (rows) and number of levels (columns): the share of the problems of
    ``source`` (every axis) whose every level kept its priority."""
    problems = per_problem(results).merge(points_frame(points), on="set", how="inner")
    problems = problems[problems["source"] == source]
    problems = problems.assign(priority_kept=problems["priority_kept"].astype(float))
    table = problems.pivot_table(index="method", columns="levels", values="priority_kept", aggfunc="mean",
                                 sort=False)
    table = table[sorted(table.columns)]
    table.columns = [f"{c} levels" for c in table.columns]
    return table.reset_index()
