"""Regression on the answers: a small seeded run whose answers are committed (golden file).

The run is paper-4r, random (60 problems, seed 11), lwr (40, seed 11) and lwr-torque (20, seed
11: the exact torque rows, the box-only methods on the inner box) with every method.
Each method's answer is compared with the file problem by problem: its status, whether it
agrees with the certified reference (the runner's ``agree``) and the scale of each level.
A scale may move by the accuracy the method states (``MethodInfo.accuracy``: SNS_ACCURACY,
1e-9, for the SNS family and the task-priority baselines, QP_ACCURACY, 1e-6, for the QP
methods): the kernels of other processors (OpenBLAS's, Core2 to AVX-512, and numba's
generic target, all tried on one machine) move the scales by at most 2e-14 for the SNS family
and the baselines, 5e-11 for the cascades and 2.3e-7 for daqp-hier; runs repeated, or on a
loaded machine, move nothing (ProxQP included).

OSQP runs under its iteration cap (100,000), not the wall-clock QP_TIME_LIMIT: its time
limit is the runner's limit of one call, CALL_TIME_LIMIT, so that what it answers does not
depend on the machine's load. Two methods answer one problem differently on different BLAS
kernels, and each may move on that many problems (KERNEL_DEPENDENT), named in the failure
all the same: qp-cascade[osqp], which stops at its iteration cap on a level of random-11-24
with AVX kernels and converges with SSE2 ones, and qp-lexls, whose configuration-space level
of random-11-29 quadprog finds inconsistent with AVX-512 kernels (scale 0) and solves with the
others.

The file holds one (problem, method) a line. After an intended change, rewrite it with
``python tests/experiments/test_golden.py --update`` and commit it with the change that
explains it.
"""

import json
import sys
from dataclasses import replace
from pathlib import Path

import pandas as pd
import pytest

from sns_vs_qp.benchmark.runner import run_benchmark
from sns_vs_qp.benchmark.specs import default_specs
from sns_vs_qp.methods import method_info
from sns_vs_qp.problem_sets import make_set
from sns_vs_qp.tolerances import CALL_TIME_LIMIT

#: Thousands of problems, or a whole run: the slow part of the suite.
pytestmark = pytest.mark.slow

GOLDEN = Path(__file__).parent / "golden" / "answers.json"
#: Problems on which a method may answer otherwise on another BLAS kernel (module docstring).
KERNEL_DEPENDENT = {"qp-cascade[osqp]": 1, "qp-lexls": 1}


def golden_specs():
    """Every method, OSQP's time limit raised so that only its iteration cap stops it."""
    return [replace(s, options={**s.options, "time_limit": CALL_TIME_LIMIT}) if s.options.get("backend") == "osqp"
            else s for s in default_specs()]


def answers(frame: pd.DataFrame) -> dict:
    """Per problem and method: status, agreement and the scale of each level."""
    frame = frame.sort_values(["problem", "method", "level"])
    return {problem: {method: {"status": rows["status"].iloc[0], "agree": bool(rows["agree"].iloc[0]),
                               "scales": [round(float(s), 12) for s in rows["scale"]]}
                      for method, rows in by_problem.groupby("method")}
            for problem, by_problem in frame.groupby("problem")}


def golden_run(folder) -> dict:
    sets = [make_set("paper-4r"), make_set("random", 60, 11), make_set("lwr", 40, 11), make_set("lwr-torque", 20, 11)]
    frame = run_benchmark(sets, golden_specs(), folder, repeats=1, progress=False)
    return answers(frame)


def dumps(value, indent: int = 0) -> str:
    """JSON with sorted keys, a dict of plain values on one line: one (problem, method) a line."""
    if not isinstance(value, dict) or not any(isinstance(v, dict) for v in value.values()):
        return json.dumps(value, sort_keys=True)
    pad = " " * (indent + 1)
    items = ",\n".join(f"{pad}{json.dumps(k)}: {dumps(v, indent + 1)}" for k, v in sorted(value.items()))
    return "{\n" + items + "\n" + " " * indent + "}"


def moved(golden: dict, now: dict, label: str) -> list[str]:
    """How the answer of the method of ``label`` on one problem moved (empty when it did not):
    a scale by more than the method's accuracy (module docstring)."""
    changes = [f"{key} {golden[key]} -> {now[key]}" for key in ("status", "agree") if golden[key] != now[key]]
    accuracy = method_info(label.partition("[")[0]).accuracy  # the label: the method, [backend] when it has one
    scales = zip(golden["scales"], now["scales"])
    if len(golden["scales"]) != len(now["scales"]) or any(abs(g - s) > accuracy for g, s in scales):
        changes.append(f"scales {golden['scales']} -> {now['scales']}")
    return changes


@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    return golden_run(tmp_path_factory.mktemp("golden"))


@pytest.fixture(scope="module")
def golden():
    return json.loads(GOLDEN.read_text())


def test_same_problems_and_methods_as_the_golden_file(fresh, golden):
    assert {p: sorted(m) for p, m in fresh.items()} == {p: sorted(m) for p, m in golden.items()}


def test_answers_match_the_golden_file(fresh, golden):
    moves = {}
    for problem, methods in sorted(golden.items()):
        for method, answer in sorted(methods.items()):
            if method in fresh.get(problem, {}) and (changes := moved(answer, fresh[problem][method], method)):
                moves.setdefault(method, []).append(f"{problem} {method}: {'; '.join(changes)}")
    lines = [line for method, found in sorted(moves.items()) if len(found) > KERNEL_DEPENDENT.get(method, 0)
             for line in found]
    assert not lines, f"answers moved on {len(lines)} (problem, method) (golden -> now):\n" + "\n".join(lines)


if __name__ == "__main__" and "--update" in sys.argv:
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        GOLDEN.write_text(dumps(golden_run(folder)) + "\n")
    print(f"wrote {GOLDEN}")
