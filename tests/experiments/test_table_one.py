"""Table I in the run folder: for each scenario the runs of every controller at the paper's
settings as stated and at the calibrated preset, beside the paper's row; the same numbers on
processes as in this process; files the report draws Table I and Figs. 1-4 from."""

from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from sns_vs_qp.closed_loop.scenarios import CALIBRATED, SETTINGS
from sns_vs_qp.closed_loop.table_one import (
    AS_STATED_HORIZON,
    FIGURE_PRESET,
    OPTIMAL_CONTROLLER,
    QP_CONTROLLER,
    TABLE_COLUMNS,
    TABLE_I_SCENARIOS,
    TABLE_PRESETS,
    controllers,
    run_label,
    table_one,
    table_one_plan,
    table_one_runs,
    write_table_one,
)
from sns_vs_qp.methods import method_names
from sns_vs_qp.report.closed_loop import closed_loop_sections, side_by_side

#: A few samples of each preset: enough to exercise every run, cheap enough for a test.
SHORT = {"paper": replace(SETTINGS, max_time=0.02), "paper-calibrated": replace(CALIBRATED, max_time=0.02)}
#: Columns that are timings (they differ from run to run).
TIMINGS = ["solve_time_median_us", "real_time_factor"]


def test_the_plan_has_both_presets_and_every_controller():
    plan = table_one_plan()
    expected = [(name, preset, method) for name in TABLE_I_SCENARIOS for preset in TABLE_PRESETS
                for _, method, _ in controllers(name)]
    assert [(name, preset, method) for preset, name, _, method, _, _ in plan] == expected
    methods = {method for *_, method, _, _ in plan}
    assert (QP_CONTROLLER[0] in methods) == (QP_CONTROLLER[0] in method_names())
    assert (OPTIMAL_CONTROLLER[0] in methods) == (OPTIMAL_CONTROLLER[0] in method_names())
    optimal = {"S2", "S2-damp", "S4"} if OPTIMAL_CONTROLLER[0] in method_names() else set()
    assert {name for _, name, role, *_ in plan if role == "optimal"} == optimal  # the paper's SNS scenarios
    for preset, *_, settings in plan:
        expected = replace(SETTINGS, max_time=AS_STATED_HORIZON) if preset == "paper" else CALIBRATED
        assert settings == expected


@pytest.mark.slow
def test_table_one_has_every_run_beside_the_paper():
    results = table_one_runs(SHORT, jobs=1)
    table = table_one(results, SHORT)
    assert list(table.columns) == list(TABLE_COLUMNS)
    assert list(zip(table["scenario"], table["preset"], table["method"])) == [
        (name, preset, run_label(method, options)) for preset, name, _, method, options, _ in table_one_plan(SHORT)]
    optimal = table.loc[table["role"] == "optimal", "method"]  # sns-optimal's answers, by sns-fast's kernel
    assert set(optimal) == {"sns-fast[optimal]"} and len(optimal) == 6
    assert table.loc[table["scenario"] == "S4", "T_tot_paper"].iloc[0] == 5.018
    assert set(table.loc[table["preset"] == "paper", "settings"]) == {"max_time 0.02"}
    calibrated = table.loc[table["preset"] == "paper-calibrated", "settings"].iloc[0]
    assert "hexagon_shift" in calibrated and "epsilon" in calibrated and "a_max_factor" in calibrated
    on_processes = table_one(table_one_runs(SHORT, jobs=2), SHORT)  # the slow runs first, back in their places
    pd.testing.assert_frame_equal(on_processes.drop(columns=TIMINGS), table.drop(columns=TIMINGS))
    printed = side_by_side(table)
    paper_rows = printed[printed["preset"] == "Table I"]
    assert list(paper_rows["scenario"]) == list(TABLE_I_SCENARIOS)
    assert paper_rows["T_tot [s]"].tolist() == [4.972, 4.917, 4.740, 5.286, 5.018]


@pytest.mark.slow
def test_the_run_folder_holds_what_the_report_draws(tmp_path):
    meta = write_table_one(tmp_path, SHORT, jobs=1)
    table = pd.read_parquet(tmp_path / "closed_loop" / "table_one.parquet")
    runs = pd.read_parquet(tmp_path / "closed_loop" / "trajectories.parquet")
    points = pd.read_parquet(tmp_path / "closed_loop" / "targets.parquet")
    drawn = table[table["preset"] == FIGURE_PRESET]
    steps = runs.groupby(["scenario", "method"], sort=False).size()
    assert list(steps.index) == list(zip(drawn["scenario"], drawn["method"]))  # the calibrated runs only
    assert (steps == round(SHORT[FIGURE_PRESET].max_time / SETTINGS.T)).all()
    assert (points.groupby("scenario").size() == 12).all()  # the hexagon twice
    top = points[points["scenario"] == "S1"][["y", "z"]].to_numpy()[0]  # the top vertex, moved
    np.testing.assert_allclose(top, [SETTINGS.hexagon_centre[1] + CALIBRATED.hexagon_shift[0],
                                     SETTINGS.hexagon_centre[2] + 0.2 + CALIBRATED.hexagon_shift[1]], atol=1e-15)
    assert meta["presets"]["paper"]["max_time"] == 0.02 and meta["figure_preset"] == FIGURE_PRESET
    table_section, figures = closed_loop_sections(tmp_path, meta)
    assert "epsilon = 3 cm" in table_section.html and "Preset paper-calibrated" in table_section.html
    assert table_section.html.count("Table I</td>") == len(TABLE_I_SCENARIOS)
    assert figures.html.count("<img src='data:image/svg+xml;base64,") == 4
    assert figures.html.count("(preset paper-calibrated)</figcaption>") == 4
