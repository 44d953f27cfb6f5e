"""Builders and checks shared by the tests (a plain module: ``from helpers import ...``)."""

import json
from pathlib import Path

import numpy as np
import pytest

from sns_vs_qp import Problem, Task
from sns_vs_qp.benchmark.executors import sequential
from sns_vs_qp.linalg import null_space_update, pinv_rank
from sns_vs_qp.tolerances import SNS_ACCURACY

#: The problem files a user opens (problems/, written by scripts/make_problem_files.py).
PROBLEMS = Path(__file__).resolve().parent.parent / "problems"
#: The example of Sect. III as a file.
PAPER_4R_FILE = PROBLEMS / "paper-4r.json"


def make_problem(levels, lower, upper, **kw):
    """Problem from a list of ``(J, xdd)`` or ``(J, xdd, drift)`` tuples, highest priority first."""
    tasks = []
    for k, level in enumerate(levels):
        J, xdd, *drift = level
        tasks.append(Task(J=np.atleast_2d(J), xdd=np.atleast_1d(xdd), drift=drift[0] if drift else None, name=f"t{k}"))
    return Problem(tasks=tuple(tasks), lower=lower, upper=upper, **kw)


def paper_4r_data(**changes) -> dict:
    """The problem of Sect. III as the dict of its file (a new copy), top-level fields changed
    (None: removed)."""
    data = json.loads(PAPER_4R_FILE.read_text())
    for key, value in changes.items():
        if value is None:
            del data[key]
        else:
            data[key] = value
    return data


def paper_4r_task_data(**changes) -> dict:
    """:func:`paper_4r_data` with fields of its first task changed."""
    data = paper_4r_data()
    data["tasks"][0].update(changes)
    return data


def assert_error_names(call, error, words, tmp_path) -> None:
    """``call()``, or ``call(tmp_path)`` when it takes an argument (it writes files), raises
    ``error`` with a message of one line holding each of ``words``."""
    with pytest.raises(error) as info:
        call(tmp_path) if call.__code__.co_argcount else call()
    message = str(info.value)
    for word in words:
        assert word in message, (word, message)
    assert "\n" not in message


def kept_conditioning(problem: Problem) -> float:
    """``cond_kept``: the largest ``max(1, |J_k|) / sigma_min`` over the pseudoinverses of ``J_k
    P_{k-1}`` the rank rule takes (eq. 3 for ``P``), at most ``1 / SNS_RANK_RTOL``."""
    P = np.eye(problem.n)
    worst = 1.0
    for task in problem.tasks:
        JP = task.J @ P
        J_norm = np.linalg.norm(task.J, 2)
        split = pinv_rank(JP, J_norm)
        if split.rank:
            sigma = np.linalg.svd(JP, compute_uv=False)[split.rank - 1]
            worst = max(worst, max(1.0, J_norm) / sigma)
        P = null_space_update(P, JP, split.pinv)
    return worst


def command_bound(problem: Problem) -> float:
    """How far the commands of ``sns`` and ``sns-fast`` may differ: ``1e-9 cond_kept (1 +
    max_k |xdd_k|)`` (docs/methods.md, *sns and sns-fast*)."""
    return SNS_ACCURACY * kept_conditioning(problem) * (1.0 + max(np.linalg.norm(t.xdd) for t in problem.tasks))


def answer_difference(problem: Problem, ref, fast) -> str | None:
    """Why ``fast`` (``sns-fast``) does not give what a user of ``ref`` (``sns``, or
    ``sns-optimal`` for ``optimal=True``) sees on ``problem``, or None when it does: the same
    status, scales to 1e-9 and commands within the bound of docs/methods.md (*sns and
    sns-fast*)."""
    scales = np.max(np.abs(fast.scales - ref.scales))
    command = np.linalg.norm(fast.qdd - ref.qdd)
    if scales > SNS_ACCURACY or command > command_bound(problem):
        return f"scales differ by {scales:.2e}, commands by {command:.2e} (bound {command_bound(problem):.2e})"
    if fast.status != ref.status:
        return f"status {fast.status} vs {ref.status}"
    return None


def path_difference(ref, fast) -> str | None:
    """Why ``fast`` did not take the decisions of ``ref``, or None when it did: the same passes
    and joints enabled again (``extras["releases"]``, when ``ref`` counts them)."""
    if fast.iterations != ref.iterations or ref.extras.get("releases") != fast.extras.get("releases"):
        return (f"iterations {fast.iterations} vs {ref.iterations}, "
                f"releases {fast.extras.get('releases')} vs {ref.extras.get('releases')}")
    return None


def decision_difference(problem: Problem, ref, fast) -> str | None:
    """:func:`answer_difference`, else :func:`path_difference`: None when ``fast`` took every
    decision of ``ref`` (for a few problems whose ties round-off cannot decide)."""
    return answer_difference(problem, ref, fast) or path_difference(ref, fast)


#: A different path to the same answer is a tie between two joints' S_max, or a sign test of a
#: multiplier at 0, that round-off decided: one problem in 2,000 of the random set with another
#: processor's compiled kernel and BLAS. At most this share of a set may take one (docs/tests.md).
TIE_SHARE = 0.005


def compare_family(problems, solve_ref, solve_fast) -> tuple[list[str], list[str], int]:
    """``solve_fast(p)`` against ``solve_ref(p)`` on ``problems``: the problems whose answers
    differ (:func:`answer_difference`), those that reach the same answer by another path
    (:func:`path_difference`: a tie), and the joints the reference enabled again in all."""
    differences, ties, releases = [], [], 0
    for p in problems:
        ref, fast = solve_ref(p), solve_fast(p)
        if why := answer_difference(p, ref, fast):
            differences.append(f"{p.name}: {why}")
        elif why := path_difference(ref, fast):
            ties.append(f"{p.name}: {why}")
        releases += ref.extras.get("releases", 0)
    return differences, ties, releases


def interrupted_after(chunks_kept: int):
    """An executor that runs chunks in this process (executors.sequential) and raises
    KeyboardInterrupt after ``chunks_kept`` of them, as Ctrl-C would."""

    def interrupted(chunks, job):
        for number, rows in enumerate(sequential(chunks, job)):
            if number == chunks_kept:
                raise KeyboardInterrupt
            yield rows

    return interrupted
