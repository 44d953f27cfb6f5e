"""What the box costs (docs/benchmark.md): on a set with rows ``G qdd <= h``, the scale a method
that takes only a box gives up on its inner box against the reference on the rows."""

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


def box_cost_sections(results: pd.DataFrame) -> list[Section]:
    """The report's section *What the box costs* (none without a set with rows)."""
    if "box" not in results.columns:
        return []
    table = box_cost_table(results)
    if table.empty:
        return []
    text = ("<p>On the sets with rows (the exact torque limits of <code>lwr-torque</code>), each method "
            "that takes only a box solves the inner box: <em>cost</em> is the reference's scale on the rows "
            "minus the method's, per level; <em>executed</em> the share of problems where it executes the "
            "level, <em>executed_on_rows</em> where the reference on the rows does.</p>")
    formats = {c: "{:.3g}".format for c in ("cost_median", "cost_p90", "cost_max")}
    return [Section("What the box costs", text + html_table(table, formatters=formats, float_format="{:.3f}".format))]
