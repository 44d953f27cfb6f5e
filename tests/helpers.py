"""Small builders shared by the tests."""

import numpy as np

from sns_vs_qp import Problem, Task
from sns_vs_qp.linalg import null_space_update, pinv_rank
from sns_vs_qp.tolerances import SNS_ACCURACY


def make_problem(levels, lower, upper, **kw):
    """Problem from a list of ``(J, xdd)`` or ``(J, xdd, drift)`` tuples, highest priority first."""
    tasks = []
    for k, level in enumerate(levels):
        J, xdd, *drift = level
        tasks.append(Task(J=np.atleast_2d(J), xdd=np.atleast_1d(xdd), drift=drift[0] if drift else None, name=f"t{k}"))
    return Problem(tasks=tuple(tasks), lower=lower, upper=upper, **kw)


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
    """Why ``fast`` (``sns-fast``) is not the answer ``ref`` (``sns``, or ``sns-optimal`` for
    ``optimal=True``) to ``problem``, or None when it is: scales to 1e-9, commands within the
    bound of docs/methods.md (*sns and sns-fast*), the same passes, status and joints enabled
    again (``extras["releases"]``, when ``ref`` counts them)."""
    scales = np.max(np.abs(fast.scales - ref.scales))
    command = np.linalg.norm(fast.qdd - ref.qdd)
    if scales > SNS_ACCURACY or command > command_bound(problem):
        return f"scales differ by {scales:.2e}, commands by {command:.2e} (bound {command_bound(problem):.2e})"
    if fast.iterations != ref.iterations or fast.status != ref.status:
        return f"iterations {fast.iterations} vs {ref.iterations}, status {fast.status} vs {ref.status}"
    if ref.extras.get("releases") != fast.extras.get("releases"):
        return f"releases {fast.extras.get('releases')} vs {ref.extras.get('releases')}"
    return None
