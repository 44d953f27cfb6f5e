"""Table I in the run folder: the runs of every controller beside the paper's row, the same
numbers on processes as in this process, files the report draws Table I and Figs. 1-4 from."""

from dataclasses import replace

import pandas as pd
import pytest

from sns_vs_qp.closed_loop.scenarios import SETTINGS
from sns_vs_qp.closed_loop.table_one import (
    QP_CONTROLLER,
    TABLE_COLUMNS,
    TABLE_I_SCENARIOS,
    controllers,
    table_one,
    table_one_runs,
    write_table_one,
)
from sns_vs_qp.methods import method_names
from sns_vs_qp.report.closed_loop import closed_loop_sections

#: A few samples: enough to exercise every run, cheap enough for a test.
SHORT = replace(SETTINGS, max_time=0.02)
#: Columns that are timings (they differ from run to run).
TIMINGS = ["solve_time_median_us", "real_time_factor"]


@pytest.mark.slow
def test_table_one_has_every_controller_beside_the_paper(tmp_path):
    results = table_one_runs(SHORT, jobs=1)
    table = table_one(results)
    assert list(table.columns) == list(TABLE_COLUMNS)
    expected = [(name, method) for name in TABLE_I_SCENARIOS for method, _ in controllers(name)]
    assert list(zip(table["scenario"], table["method"])) == expected
    assert table.loc[table["scenario"] == "S4", "T_tot_paper"].iloc[0] == 5.018
    assert (QP_CONTROLLER[0] in set(table["method"])) == (QP_CONTROLLER[0] in method_names())
    assert list(table["role"]) == ["paper", "qp"] * len(TABLE_I_SCENARIOS)
    on_processes = table_one(table_one_runs(SHORT, jobs=2))  # sns-fast's runs last, back in their places
    pd.testing.assert_frame_equal(on_processes.drop(columns=TIMINGS), table.drop(columns=TIMINGS))


@pytest.mark.slow
def test_the_run_folder_holds_what_the_report_draws(tmp_path):
    meta = write_table_one(tmp_path, SHORT, jobs=1)
    table = pd.read_parquet(tmp_path / "closed_loop" / "table_one.parquet")
    runs = pd.read_parquet(tmp_path / "closed_loop" / "trajectories.parquet")
    points = pd.read_parquet(tmp_path / "closed_loop" / "targets.parquet")
    assert len(table) == 2 * len(TABLE_I_SCENARIOS)
    steps = runs.groupby(["scenario", "method"], sort=False).size()
    assert list(steps.index) == list(zip(table["scenario"], table["method"]))
    assert (steps == round(SHORT.max_time / SHORT.T)).all()
    assert (points.groupby("scenario").size() == 12).all()  # the hexagon twice
    assert meta["settings"]["max_time"] == SHORT.max_time
    table_section, figures = closed_loop_sections(tmp_path, meta)
    assert "mean e_d [rad] (paper)" in table_section.html and "epsilon = 3 cm" in table_section.html
    assert figures.html.count("<img src='data:image/svg+xml;base64,") == 4
