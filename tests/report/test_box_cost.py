"""The report's *What the box costs* on a results table made by hand."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from sns_vs_qp.report.box_cost import box_cost_sections, box_cost_table, row_use_table


def rows(method: str, box: str, scales: list[float], references: list[float]) -> list[dict]:
    return [{"set": "t", "problem_id": i, "method": method, "level": 0, "box": box, "scale": s, "compared": True,
             "status": "scaled", "reference_scale": r} for i, (s, r) in enumerate(zip(scales, references))]


def test_the_cost_is_the_reference_on_the_rows_less_the_box_only_method():
    frame = pd.DataFrame(rows("qp-cascade[daqp]", "box", [1.0, 0.8, 0.5, 0.0], [1.0, 0.8, 0.5, 0.0])
                         + rows("sns", "inner", [0.9, 0.8, 0.0, 0.0], [0.9, 0.8, 0.1, 0.0]))
    row = box_cost_table(frame).iloc[0]
    assert (row["set"], row["method"], row["level"], row["problems"]) == ("t", "sns", 1, 4)
    assert row["cost_max"] == 0.5 and row["cost_median"] == pytest.approx(0.05)
    assert row["executed"] == 0.5 and row["executed_on_rows"] == 0.75


def test_no_set_with_rows_no_section():
    assert box_cost_sections(pd.DataFrame(rows("sns", "box", [1.0], [1.0]))) == []


def test_a_level_the_benchmark_does_not_compare_is_not_costed():
    frame = pd.DataFrame(rows("qp-cascade[daqp]", "box", [1.0], [1.0]) + rows("sns", "inner", [0.5], [0.5]))
    lower = frame.assign(level=1, compared=False, scale=0.0, reference_scale=1.0)
    table = box_cost_table(pd.concat([frame, lower], ignore_index=True))
    assert table["level"].tolist() == [1] and table["cost_max"].tolist() == [0.5]


def test_every_method_on_a_set_with_rows_has_its_row_use_and_both_agreements():
    frame = pd.DataFrame(rows("qp-cascade[daqp]", "box", [1.0] * 4, [1.0] * 4)
                         + rows("sns", "inner", [1.0] * 4, [1.0] * 4) + rows("tp-clip", "box", [1.0] * 2, [1.0] * 2))
    frame["set"] = ["t"] * 8 + ["free"] * 2  # tp-clip only on a set without rows
    frame["row_use"] = [0.2, 0.4, 0.6, 0.8, 0.1, 0.3, 0.5, np.nan, np.nan, np.nan]  # sns failed on problem 3
    frame["agree"] = [True] * 8 + [True, False]
    frame["agree_rows"] = [True] * 4 + [True, False, False, False] + [True, False]
    table = row_use_table(frame).set_index("method")
    assert table.index.tolist() == ["qp-cascade[daqp]", "sns"] and table["box"].tolist() == ["box", "inner"]
    assert table.loc["qp-cascade[daqp]", "row_use_median"] == pytest.approx(0.5)
    assert table.loc["qp-cascade[daqp]", "row_use_p90"] == pytest.approx(0.74)
    assert table.loc["qp-cascade[daqp]", "row_use_max"] == 0.8
    assert (table.loc["sns", "row_use_median"], table.loc["sns", "row_use_max"]) == (0.3, 0.5)
    assert table["agree_rate"].tolist() == [1.0, 1.0] and table["agree_rows_rate"].tolist() == [1.0, 0.25]
    [section] = box_cost_sections(frame)
    assert section.title == "What the box costs"
    assert "row_<wbr>use_<wbr>median" in section.html and "cost_<wbr>max" in section.html


def test_results_without_the_rows_columns_have_no_row_use_table():
    assert row_use_table(pd.DataFrame(rows("sns", "inner", [1.0], [1.0]))).empty
