"""Regression on agreement: a small seeded run whose summary is committed (golden file).

A change that moves any method's agreement with the exact reference, its suboptimal rate
or its success rate shows here. After an intended change, rewrite the file with
``python tests/test_golden.py --update`` and commit it with the change that explains it.
"""

import json
import sys
from pathlib import Path

import pytest

from sns_vs_qp.benchmark.runner import default_specs, run_benchmark
from sns_vs_qp.problem_sets import make_set
from sns_vs_qp.report.summary import method_summary

#: Thousands of problems, or a whole run: the slow part of the suite.
pytestmark = pytest.mark.slow

GOLDEN = Path(__file__).parent / "golden" / "agreement.json"
RATES = ("success_rate", "agree_rate", "suboptimal_rate", "above_reference_rate", "priority_kept_rate")
#: One problem in the smaller set: what a platform's round-off may move.
TOLERANCE = 0.03
#: Methods whose answers depend on the machine's load or vary from run to run: OSQP stops at
#: its wall-clock time limit (QP_TIME_LIMIT), ProxQP's answers vary between runs
#: (docs/qp.md). Their rates are held to a wider band: ten problems of the 101.
VARIABLE = {"qp-cascade[osqp]", "qp-cascade[proxqp]"}
VARIABLE_TOLERANCE = 0.1


def golden_summary(folder) -> dict:
    sets = [make_set("paper-4r"), make_set("random", 60, 11), make_set("lwr", 40, 11)]
    frame = run_benchmark(sets, default_specs(), folder, repeats=1, progress=False)
    table = method_summary(frame).set_index("method")
    return {m: {r: round(float(table.loc[m, r]), 6) for r in RATES} for m in table.index}


@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    return golden_summary(tmp_path_factory.mktemp("golden"))


def test_same_methods_as_the_golden_file(fresh):
    assert sorted(fresh) == sorted(json.loads(GOLDEN.read_text()))


@pytest.mark.parametrize("rate", RATES)
def test_rates_match_the_golden_file(fresh, rate):
    golden = json.loads(GOLDEN.read_text())
    moved = {m: (golden[m][rate], fresh[m][rate]) for m in golden if m in fresh
             and abs(golden[m][rate] - fresh[m][rate]) > (VARIABLE_TOLERANCE if m in VARIABLE else TOLERANCE)}
    assert not moved, f"{rate} moved (golden, now): {moved}"


if __name__ == "__main__" and "--update" in sys.argv:
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        GOLDEN.write_text(json.dumps(golden_summary(folder), indent=1, sort_keys=True) + "\n")
    print(f"wrote {GOLDEN}")
