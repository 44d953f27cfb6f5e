"""The report's *Weighted against strict* numbers on a results table made by hand."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from sns_vs_qp.report.weighted import weighted_sections, weighted_table


def rows(method: str, errors: list[float], statuses: list[str] | None = None) -> list[dict]:
    statuses = statuses or ["scaled"] * len(errors)
    return [{"set": "s", "problem_id": i, "method": method, "level": 0, "task_error": e, "xdd_norm": 1.0,
             "reference_task_error": 0.0, "status": st} for i, (e, st) in enumerate(zip(errors, statuses))]


def test_priority_is_kept_where_level_one_is_within_accuracy_of_the_strict_optimum():
    strict = rows("qp-lexls", [1.0, 1.0, 1.0, 1.0])
    weighted = rows("qp-weighted[quadprog,1e2]", [1.0 + 1e-6, 1.0 + 3e-6, 1.5, np.nan], ["scaled"] * 3 + ["failed"])
    table = weighted_table(pd.DataFrame(strict + weighted))
    row = table.iloc[0]
    assert (row["set"], row["method"], row["problems"]) == ("s", "qp-weighted[quadprog,1e2]", 4)
    assert row["priority_kept"] == pytest.approx(1 / 3)  # 1e-6 <= 2e-6; 3e-6 and 0.5 are not
    assert row["excess_median"] == pytest.approx(3e-6)
    assert row["failed"] == 0.25 and row["infeasible"] == 0.0


def test_without_qp_lexls_the_reference_is_the_strict_optimum_and_no_label_no_section():
    weighted = pd.DataFrame(rows("qp-weighted[quadprog,1e4]", [0.0, 1.0]))
    assert weighted_table(weighted).iloc[0]["priority_kept"] == 0.5
    assert "the reference's" in weighted_sections(weighted)[0].html
    assert weighted_sections(pd.DataFrame(rows("sns", [0.0]))) == []
