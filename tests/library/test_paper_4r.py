"""The three answers of Sect. III (planar 4R arm), and the CLI on that file."""

import numpy as np
import pytest

from sns_vs_qp import load_problem, solve
from sns_vs_qp.cli import main
from sns_vs_qp.problem_sets.paper_4r import PAPER_4R_ANSWERS, PAPER_4R_FILE


@pytest.mark.parametrize("method", sorted(PAPER_4R_ANSWERS))
def test_paper_4r(method):
    qdd, scales = PAPER_4R_ANSWERS[method]
    sol = solve(load_problem(PAPER_4R_FILE), method)
    np.testing.assert_allclose(sol.qdd, qdd, atol=1e-9, rtol=0)
    np.testing.assert_allclose(sol.scales, scales, atol=1e-9, rtol=0)


def test_paper_4r_minimum_norm_primary_task():
    """Sect. III: J1^# xdd1 = (1.9091, -1.7727, 0.9545, -2.7273), inside the bounds."""
    p = load_problem(PAPER_4R_FILE)
    qdd1 = np.linalg.pinv(p.tasks[0].J) @ p.tasks[0].xdd
    np.testing.assert_allclose(qdd1, [1.9091, -1.7727, 0.9545, -2.7273], atol=1e-4)


def test_tp_clip_computes_the_paper_unclipped_command():
    sol = solve(load_problem(PAPER_4R_FILE), "tp-clip")
    np.testing.assert_allclose(sol.extras["unclipped"], [2.125, -1.125, -0.125, -3.375], atol=1e-9)
    assert sol.status == "clipped"


@pytest.mark.slow
def test_cli_solve_table(capsys):
    assert main(["solve", str(PAPER_4R_FILE)]) == 0
    out = capsys.readouterr().out
    assert "sns" in out and "tp-scaled" in out and "(1, 0.5)" in out and "(2, -1.5, 0.5, -3)" in out


def test_cli_methods(capsys):
    assert main(["methods"]) == 0
    assert "sns" in capsys.readouterr().out.split()


def test_cli_errors(capsys, tmp_path):
    assert main(["solve", str(tmp_path / "none.json")]) == 2
    assert "none.json: no such file" in capsys.readouterr().err
    assert main(["solve", str(PAPER_4R_FILE), "--method", "magic"]) == 2
    assert "unknown method 'magic'" in capsys.readouterr().err
