"""Weighted against strict (docs/methods.md, *qp-weighted*): how much of level 1 one weighted
QP gives up to the levels below it, per set and weight ratio, against the strict optimum."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..solution import NO_COMMAND
from ..tolerances import QP_ACCURACY
from .tables import Section, html_table

#: The method whose labels are compared, and the strict optimum of level 1 they are compared
#: with: ``qp-lexls``'s level-1 error, the least the box allows (the reference's when it did not run).
WEIGHTED, STRICT = "qp-weighted", "qp-lexls"


def weighted_table(results: pd.DataFrame) -> pd.DataFrame:
    """Per set and ``qp-weighted`` label: ``priority_kept``, the share of answered problems whose
    level-1 error is at most the strict optimum's plus ``QP_ACCURACY (1 + |xdd_1|)``; the excess
    of level-1 error over the strict optimum (median and p99); the shares ``failed`` (no answer)
    and ``infeasible`` (no level executed)."""
    first = results[results["level"] == 0]
    weighted = first[first["method"].str.partition("[")[0] == WEIGHTED]
    strict = first[first["method"] == STRICT].set_index(["set", "problem_id"])["task_error"]
    rows = []
    for (set_name, method), group in weighted.groupby(["set", "method"], sort=False):
        keys = pd.MultiIndex.from_frame(group[["set", "problem_id"]])
        optimum = strict.reindex(keys).to_numpy() if len(strict) else group["reference_task_error"].to_numpy()
        answered = ~group["status"].isin(NO_COMMAND).to_numpy() & np.isfinite(optimum)
        excess = (group["task_error"].to_numpy() - optimum)[answered]
        bound = QP_ACCURACY * (1.0 + group["xdd_norm"].to_numpy()[answered])
        above = np.maximum(excess, 0.0)
        some = bool(answered.any())
        rows.append({
            "set": set_name, "method": method, "problems": len(group),
            "priority_kept": float(np.mean(excess <= bound)) if some else np.nan,
            "excess_median": float(np.median(above)) if some else np.nan,
            "excess_p99": float(np.percentile(above, 99)) if some else np.nan,
            "failed": float(group["status"].isin(NO_COMMAND).mean()),
            "infeasible": float((group["status"] == "infeasible").mean()),
        })
    return pd.DataFrame(rows)


def weighted_sections(results: pd.DataFrame) -> list[Section]:
    """The report's section *Weighted against strict* (none when no ``qp-weighted`` label ran)."""
    table = weighted_table(results)
    if table.empty:
        return []
    strict = STRICT if (results["method"] == STRICT).any() else "the reference"
    text = (f"<p>One weighted QP per label (the weight ratio in brackets) against strict priority: "
            f"<em>priority_kept</em> is the share of problems whose level-1 error is at most {strict}'s, "
            f"the least the box allows, plus {QP_ACCURACY:g} (1 + |xdd_1|); <em>excess</em> the level-1 "
            "error above it.</p>")
    formats = {c: "{:.3g}".format for c in ("excess_median", "excess_p99")}
    return [Section("Weighted against strict", text + html_table(table, formatters=formats,
                                                                   float_format="{:.3f}".format))]
