"""A method on the first problems of each set only (the runner's ``subset``, docs/benchmark.md):
exactly those rows, the others on every problem; a resume goes on with the same subset and
refuses another; the report and its speed ratios read the problems each method ran."""

import re

import numpy as np
import pandas as pd
import pytest
from helpers import interrupted_after

from sns_vs_qp.benchmark.main_job import settings_text
from sns_vs_qp.benchmark.runner import run_benchmark
from sns_vs_qp.benchmark.specs import MethodSpec
from sns_vs_qp.benchmark.store import FolderError
from sns_vs_qp.problem_sets import make_set
from sns_vs_qp.report import summary
from sns_vs_qp.report.build import build_report

SPECS = [MethodSpec("sns", "sns"), MethodSpec("tp-clip", "tp-clip"),
         MethodSpec("qp-cascade[quadprog]", "qp-cascade", {"backend": "quadprog"})]
LABEL, COUNT, FIRST = "qp-cascade[quadprog]", 12, 5
SUBSET = {LABEL: FIRST}
KEYS = ["set", "problem_id", "method", "level"]


@pytest.fixture(scope="module")
def sets():
    return [make_set("paper-4r"), make_set("random", COUNT, 1), make_set("lwr-torque", COUNT, 1)]


@pytest.fixture(scope="module")
def whole(sets, tmp_path_factory):
    folder = tmp_path_factory.mktemp("subset")
    run_benchmark(sets, SPECS, folder, repeats=1, chunk_size=4, progress=False, isolated=False, subset=SUBSET)
    return folder


def _numbers(frame):
    return frame[[*KEYS, "status", "scale", "agree"]].sort_values(KEYS).reset_index(drop=True)


def test_the_subset_label_solves_the_first_problems_of_each_set_the_others_every_problem(whole):
    results = pd.read_parquet(whole / "results.parquet")
    ids = results.groupby(["set", "method"])["problem_id"].agg(lambda i: sorted(set(i)))
    for set_name, count in (("paper-4r", 1), ("random", COUNT), ("lwr-torque", COUNT)):
        assert ids[set_name, LABEL] == list(range(min(count, FIRST)))
        for spec in SPECS[:2]:
            assert ids[set_name, spec.label] == list(range(count))
    problems = summary.method_summary(results).set_index("method")["problems"]
    assert problems.to_dict() == {"sns": 1 + 2 * COUNT, "tp-clip": 1 + 2 * COUNT, LABEL: 1 + 2 * FIRST}


def test_a_resume_goes_on_with_the_subset_and_refuses_another(sets, whole, tmp_path):
    with pytest.raises(KeyboardInterrupt):
        run_benchmark(sets, SPECS, tmp_path, repeats=1, chunk_size=4, executor=interrupted_after(3), progress=False,
                      isolated=False, subset=SUBSET)
    kept = pd.read_parquet(tmp_path / "results.parquet")
    assert kept[["set", "problem_id"]].drop_duplicates().shape[0] == 1 + 2 * 4  # paper-4r, two chunks of 4
    with pytest.raises(FolderError, match=r"subset"):
        run_benchmark(sets, SPECS, tmp_path, repeats=1, chunk_size=4, resume=True, progress=False, isolated=False)
    with pytest.raises(FolderError, match=rf"subset\.qp-cascade\[quadprog\]: {FIRST} -> {FIRST + 1}"):
        run_benchmark(sets, SPECS, tmp_path, repeats=1, chunk_size=4, resume=True, progress=False, isolated=False,
                      subset={LABEL: FIRST + 1})
    resumed = run_benchmark(sets, SPECS, tmp_path, repeats=1, chunk_size=4, resume=True, progress=False,
                            isolated=False, subset=SUBSET)
    pd.testing.assert_frame_equal(_numbers(resumed), _numbers(pd.read_parquet(whole / "results.parquet")))


def test_the_speed_ratios_hold_each_method_against_the_baseline_on_its_own_problems(whole):
    results = pd.read_parquet(whole / "results.parquet")
    ratios = summary.speed_ratios(results, baseline="sns").set_index("method")
    first = results[(results["level"] == 0) & (results["problem_id"] < FIRST)]
    own = first.loc[first["method"] == LABEL, "solve_time"].to_numpy()
    base = first.loc[first["method"] == "sns", "solve_time"].to_numpy()
    assert own.size == base.size == 1 + 2 * FIRST
    np.testing.assert_allclose(ratios.at[LABEL, "median / sns"], np.median(own) / np.median(base), rtol=1e-12)
    np.testing.assert_allclose(ratios.at[LABEL, "p99 / sns"], np.percentile(own, 99) / np.percentile(base, 99),
                               rtol=1e-12)
    assert ratios.at["sns", "median / sns"] == 1.0


def test_the_report_builds_and_its_verdict_counts_the_problems_each_method_ran(whole):
    page = build_report(whole).read_text()
    for set_name, problems in (("paper-4r", 1), ("random", FIRST), ("lwr-torque", FIRST)):
        row = re.search(rf"<td>{set_name}</td><td>[^<]*</td><td>{re.escape(LABEL)}</td>\s*<td>(\d+)</td>", page)
        assert row is not None and int(row[1]) == problems
        row = re.search(rf"<td>{set_name}</td><td>[^<]*</td><td>tp-clip</td>\s*<td>(\d+)</td>", page)
        assert row is not None and int(row[1]) == (1 if set_name == "paper-4r" else COUNT)


def test_the_settings_text_names_the_labels_on_fewer_problems(sets):
    text = settings_text(sets, SPECS, 3, SUBSET)
    assert text == (f"sets paper-4r (1), random ({COUNT}), lwr-torque ({COUNT}); 3 methods; 3 timed calls per "
                    f"problem and method; {LABEL} on the first {FIRST} problems of each set")
    assert settings_text(sets, SPECS, 3, {LABEL: COUNT}) == settings_text(sets, SPECS, 3, {})
