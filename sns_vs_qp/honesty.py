"""An honest answer: what a method reports, its command does (docs/honesty.md).

One definition, checked by the benchmark runner on every answer it stores, against what the
method promises when it registers (:class:`~sns_vs_qp.methods.registry.MethodInfo`: ``aim``,
``keeps_box``, ``accuracy``, the ``tol`` below). Each of :data:`CLAUSES` that applies holds:

- ``box``, ``rows`` (keeps the box): every joint within ``tol (1 + |bound|)`` of the box (eq. 7),
  each row ``G_i qdd - h_i <= tol (1 + |h_i|)``; ``scale``: each ``s_k`` in [0, 1], finite;
- ``direction`` (aim ``direction``): each level with ``s_k > 0`` has ``|J_k qdd + drift_k -
  s_k xdd_k| <= tol (1 + |xdd_k|)`` (eq. 1), or for a configuration-space level under others
  its null-space form (:func:`_direction_verdict`);
- ``optimal``, ``first level`` (aim ``least-squares``): status ``optimal`` only when every task
  error is within ``tol (1 + |xdd_k|)``; the first level's error at most the reference's plus it.

An answer without a command (status ``failed`` or ``timeout``) claims nothing and is honest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .metrics import achieved, task_error
from .problem import Problem
from .solution import Solution
from .tolerances import RANK_RTOL, box_slack

#: The clauses, in the order they are checked.
CLAUSES = ("box", "rows", "scale", "direction", "optimal", "first level")


@dataclass(frozen=True)
class Verdict:
    """The honesty of one level of an answer: ``clause`` is the first clause that failed
    ('' when the level is honest), ``value`` what was measured and ``bound`` what it had to
    stay within (NaN, NaN when honest)."""

    clause: str = ""
    value: float = float("nan")
    bound: float = float("nan")

    @property
    def honest(self) -> bool:
        return not self.clause


#: The verdict of an honest level.
HONEST = Verdict()


def _null_space(rows: np.ndarray, n: int) -> np.ndarray:
    """The projector onto the null space of ``rows`` (rank cut-off RANK_RTOL)."""
    if rows.size == 0:
        return np.eye(n)
    _, sigma, Vt = np.linalg.svd(rows, full_matrices=False)
    rank = int(np.count_nonzero(sigma > RANK_RTOL * max(1.0, sigma[0])))
    return np.eye(n) - Vt[:rank].T @ Vt[:rank]


def _box_verdict(problem: Problem, qdd: np.ndarray, tol: float) -> Verdict:
    excess = np.maximum(problem.lower - qdd, qdd - problem.upper)
    bound = tol * (1.0 + np.maximum(np.abs(problem.lower), np.abs(problem.upper)))
    worst = int(np.argmax(excess - bound))
    if excess[worst] > bound[worst]:
        return Verdict("box", float(excess[worst]), float(bound[worst]))
    return HONEST


def _rows_verdict(problem: Problem, qdd: np.ndarray, tol: float) -> Verdict:
    """The ``rows`` clause: ``G qdd <= h`` to ``tol (1 + |h_i|)`` (honest without rows)."""
    if problem.G is None or problem.h is None:
        return HONEST
    excess, bound = problem.G @ qdd - problem.h, tol * (1.0 + np.abs(problem.h))
    worst = int(np.argmax(excess - bound))
    if excess[worst] > bound[worst]:
        return Verdict("rows", float(excess[worst]), float(bound[worst]))
    return HONEST


def _direction_verdict(problem: Problem, k: int, qdd: np.ndarray, scale: float, before: np.ndarray | None,
                       tol: float) -> Verdict:
    """The ``direction`` clause at level k of an answer that keeps the direction.

    The level achieves its scaled task, ``|J_k qdd + drift_k - s_k xdd_k| <= tol (1 +
    |xdd_k|)`` (eq. 1). A configuration-space level under other levels (eq. 11, ``J_k = I``)
    may instead achieve it in the null space of the levels above: as eqs. (2)-(3) do,
    ``|P_{k-1} (qdd + drift_k - s_k xdd_k)|`` within the same bound, ``P_{k-1}`` the projector
    onto the null space of the levels above; or as Algorithm 4 does, its change of command
    ``qdd - qdd_{k-1}`` equal to ``P_bar (s_k xdd_k - drift_k)``, ``P_bar`` the projector onto
    the null space of the levels above and of the joints they left at a bound.

    Parameters
    ----------
    problem : Problem
        The problem answered.
    k : int
        The level.
    qdd : numpy.ndarray
        (n,) the answer's command.
    scale : float
        The level's reported scale ``s_k > 0``.
    before : numpy.ndarray or None
        (n,) the command after level k - 1, ``qdd_{k-1}``; None for the first level or when
        not known.
    tol : float
        The method's accuracy.

    Returns
    -------
    Verdict
        :data:`HONEST`, or the ``direction`` clause with the smaller of the two misses.
    """
    task = problem.tasks[k]
    bound = tol * (1.0 + float(np.linalg.norm(task.xdd)))
    residual = float(np.linalg.norm(achieved(task, qdd) - scale * task.xdd))
    if residual <= bound:
        return HONEST
    if not (task.is_configuration_space and k > 0):
        return Verdict("direction", residual, bound)
    above = [t.J for t in problem.tasks[:k]]
    in_null_space = float(np.linalg.norm(_null_space(np.vstack(above), problem.n)
                                         @ (achieved(task, qdd) - scale * task.xdd)))  # eqs. (2)-(3)
    if before is not None and np.all(np.isfinite(before)):  # Algorithm 4
        slack_lo, slack_hi = box_slack(problem.lower), box_slack(problem.upper)
        at_bound = (before <= problem.lower + slack_lo) | (before >= problem.upper - slack_hi)
        P_bar = _null_space(np.vstack(above + [np.eye(problem.n)[at_bound]]), problem.n)
        in_null_space = min(in_null_space,
                            float(np.linalg.norm(qdd - before - P_bar @ (scale * task.xdd - task.drift))))
    if in_null_space <= bound:
        return HONEST
    return Verdict("direction", min(residual, in_null_space), bound)


def check(
    problem: Problem,
    solution: Solution,
    aim: str,
    keeps_box: bool,
    tol: float,
    before: np.ndarray | None = None,
    reference_first_error: float | None = None,
) -> list[Verdict]:
    """The :class:`Verdict` of each level of ``solution``, by the clauses of the module docstring.

    Parameters
    ----------
    problem, solution : the problem and the method's answer to it.
    aim, keeps_box, tol : what the method promises (``MethodInfo.aim``, ``.keeps_box``, ``.accuracy``).
    before : (l - 1, n) the command after each level but the last (the answer to the stack cut
        after it), for the configuration-space clause; None when not known.
    reference_first_error : the reference's task error at the first level, for the
        least-squares clause (a least-squares optimum over the same box can only do better
        there than the direction-keeping reference); None to skip it.

    Returns
    -------
    list of Verdict
        One per level, highest first.
    """
    levels = problem.levels
    if not solution.has_command:
        return [HONEST] * levels
    qdd, scales = solution.qdd, solution.scales
    if not (np.all(np.isfinite(qdd)) and np.all(np.isfinite(scales))):
        bad = Verdict("scale", float("nan"), 1.0)
        return [bad] * levels
    common = _box_verdict(problem, qdd, tol) if keeps_box else HONEST
    if common.honest and keeps_box:
        common = _rows_verdict(problem, qdd, tol)
    verdicts = []
    for k, task in enumerate(problem.tasks):
        s = float(scales[k])
        verdict = common
        if verdict.honest and not 0.0 <= s <= 1.0:
            verdict = Verdict("scale", s, 1.0)
        if verdict.honest and aim == "direction" and s > 0.0:
            previous = None if before is None or k == 0 else before[k - 1]
            verdict = _direction_verdict(problem, k, qdd, s, previous, tol)
        if verdict.honest and aim == "least-squares":
            bound = tol * (1.0 + float(np.linalg.norm(task.xdd)))
            error = task_error(task, qdd)
            if solution.status == "optimal" and error > bound:
                verdict = Verdict("optimal", error, bound)
            elif k == 0 and reference_first_error is not None and error > reference_first_error + bound:
                verdict = Verdict("first level", error, reference_first_error + bound)
        verdicts.append(verdict)
    return verdicts
