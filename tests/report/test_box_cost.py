"""The report's *What the box costs* on a results table made by hand."""

from __future__ import annotations

import pandas as pd
import pytest

from sns_vs_qp.report.box_cost import box_cost_sections, box_cost_table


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
