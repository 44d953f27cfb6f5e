"""The three answers of Sect. III (planar 4R arm), and the CLI on that file."""

import numpy as np
import pytest
from helpers import PAPER_4R_FILE

from sns_vs_qp import solve
from sns_vs_qp.cli import main
from sns_vs_qp.problem_sets.paper_4r import PAPER_4R_ANSWERS


@pytest.mark.parametrize("method", sorted(PAPER_4R_ANSWERS))
def test_the_answers_of_sect_iii_to_1e9(paper_4r, method):
    qdd, scales = PAPER_4R_ANSWERS[method]
    sol = solve(paper_4r, method)
    np.testing.assert_allclose(sol.qdd, qdd, atol=1e-9, rtol=0)
    np.testing.assert_allclose(sol.scales, scales, atol=1e-9, rtol=0)


def test_the_minimum_norm_primary_command_is_the_papers(paper_4r):
    """Sect. III: J1^# xdd1 = (1.9091, -1.7727, 0.9545, -2.7273), to its four decimals."""
    p = paper_4r
    qdd1 = np.linalg.pinv(p.tasks[0].J) @ p.tasks[0].xdd
    np.testing.assert_allclose(qdd1, [1.9091, -1.7727, 0.9545, -2.7273], atol=1e-4)


def test_tp_clip_computes_the_papers_unclipped_command_and_clips_it(paper_4r):
    sol = solve(paper_4r, "tp-clip")
    np.testing.assert_allclose(sol.extras["unclipped"], [2.125, -1.125, -0.125, -3.375], atol=1e-9)
    assert sol.status == "clipped"


@pytest.mark.slow
def test_cli_solve_prints_each_methods_scales_and_command(capsys):
    assert main(["solve", str(PAPER_4R_FILE)]) == 0
    out = capsys.readouterr().out
    assert "sns" in out and "tp-scaled" in out and "(1, 0.5)" in out and "(2, -1.5, 0.5, -3)" in out


def test_cli_methods_lists_sns(capsys):
    assert main(["methods"]) == 0
    assert "sns" in capsys.readouterr().out.split()


def test_cli_solve_names_a_missing_file_and_an_unknown_method_with_status_2(capsys, tmp_path):
    assert main(["solve", str(tmp_path / "none.json")]) == 2
    assert "none.json: no such file" in capsys.readouterr().err
    assert main(["solve", str(PAPER_4R_FILE), "--method", "magic"]) == 2
    assert "unknown method 'magic'" in capsys.readouterr().err
