"""What the box costs (docs/benchmark.md): on a set with rows ``G qdd <= h``, the scale a method
that takes only a box gives up on its inner box against the reference on the rows, and for every
method the rows' use and its agreement with the reference on the rows."""

from __future__ import annotations

import numpy as np
import pandas as pd

from .tables import Section, html_table


def box_cost_table(results: pd.DataFrame) -> pd.DataFrame:
    """Per set with rows, box-only method (``box == "inner"``) and level: ``cost``, the
    reference's scale on the rows (read from the rows of the methods that took them) minus the
    method's, median, p90 and max over the problems; ``executed``, the share of problems where
    the method executes the level (scale > 0), and ``executed_on_rows``, where the reference
    on the rows does. Levels are those the benchmark compares (``compared``), answers with
    scales (not ``clipped``: its scales are nominal)."""
    on_rows = results[results["box"] == "box"].drop_duplicates(["set", "problem_id", "level"])
    reference = on_rows.set_index(["set", "problem_id", "level"])["reference_scale"]
    inner = results[(results["box"] == "inner") & results["compared"] & (results["status"] != "clipped")]
    rows = []
    for (set_name, method, level), group in inner.groupby(["set", "method", "level"], sort=False):
        keys = pd.MultiIndex.from_frame(group[["set", "problem_id", "level"]])
        on = reference.reindex(keys).to_numpy()
        known = np.isfinite(on)
        if not known.any():
            continue
        cost = on[known] - group["scale"].to_numpy()[known]
        rows.append({"set": set_name, "method": method, "level": int(level) + 1, "problems": int(known.sum()),
                     "cost_median": float(np.median(cost)), "cost_p90": float(np.percentile(cost, 90)),
                     "cost_max": float(cost.max()), "executed": float(np.mean(group["scale"].to_numpy()[known] > 0)),
                     "executed_on_rows": float(np.mean(on[known] > 0))})
    return pd.DataFrame(rows)


def row_use_table(results: pd.DataFrame) -> pd.DataFrame:
    """Per set with rows (a method solved its inner box, or the rows come in pairs) and method,
    every method: ``row_use`` (metrics.two_sided_row_use: on lwr-torque the largest
    ``|tau_i| / T_max,i``) median, p90 and max over the answered problems; ``agree_rate``,
    agreement with the reference on the box the method solved, and ``agree_rows_rate``, with the
    reference on the rows (what the user gets). Empty for results without these columns."""
    if not {"box", "row_use", "agree_rows"} <= set(results.columns):
        return pd.DataFrame()
    calls = results.drop_duplicates(["set", "problem_id", "method"])
    with_rows = set(calls.loc[(calls["box"] == "inner") | calls["row_use"].notna(), "set"])
    rows = []
    for (set_name, method), group in calls[calls["set"].isin(with_rows)].groupby(["set", "method"], sort=False):
        use = group["row_use"].dropna().to_numpy(dtype=float)
        box = "inner" if (group["box"] == "inner").any() else "box"
        rows.append({"set": set_name, "method": method, "box": box, "problems": len(group),
                     "row_use_median": float(np.median(use)) if use.size else np.nan,
                     "row_use_p90": float(np.percentile(use, 90)) if use.size else np.nan,
                     "row_use_max": float(use.max()) if use.size else np.nan,
                     "agree_rate": float(group["agree"].mean()), "agree_rows_rate": float(group["agree_rows"].mean())})
    return pd.DataFrame(rows)


def box_cost_sections(results: pd.DataFrame) -> list[Section]:
    """The report's section *What the box costs* (none without a set with rows)."""
    if "box" not in results.columns:
        return []
    cost, use = box_cost_table(results), row_use_table(results)
    if cost.empty and use.empty:
        return []
    html = ""
    if not cost.empty:
        html += ("<p>On the sets with rows (the exact torque limits of <code>lwr-torque</code>), each method "
                 "that takes only a box solves the inner box: <em>cost</em> is the reference's scale on the rows "
                 "minus the method's, per level; <em>executed</em> the share of problems where it executes the "
                 "level, <em>executed_on_rows</em> where the reference on the rows does.</p>")
        formats = {c: "{:.3g}".format for c in ("cost_median", "cost_p90", "cost_max")}
        html += html_table(cost, formatters=formats, float_format="{:.3f}".format)
    if not use.empty:
        html += ("<p>What every method's command uses of the rows, <em>row_use</em>: 0 at their middle, 1 on a "
                 "bound (on <code>lwr-torque</code> the largest |&tau;<sub>i</sub>| / &tau;<sub>max,i</sub>). "
                 "<em>agree_rows</em> is the agreement with the reference on the rows, what the user gets, which "
                 "the verdict ranks by; <em>agree</em> the agreement on the box the method solved (the inner "
                 "box for <em>box</em> = inner).</p>")
        html += html_table(use, float_format="{:.3f}".format)
    return [Section("What the box costs", html)]
