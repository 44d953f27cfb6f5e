"""``qp-cascade``: the lexicographic cascade of QPs with slack-based scaling, and its exact
form, the reference answer of the metrics.

Level k, variables ``(qdd, t)``, scale ``s_k = 1 - t``:

    minimize    1/2 (alpha |qdd|^2 + t^2 / alpha)
    subject to  J_k qdd + t xdd_k = xdd_k - drift_k     i.e. J_k qdd + drift_k = s_k xdd_k (eq. 1)
                J_i qdd = s_i' xdd_i - drift_i           every level i < k solved, frozen
                lower <= qdd <= upper,  0 <= t <= 1      the box (eq. 7)

The scale multiplies ``xdd_k`` only, so the direction of the task is kept and the drift is
always compensated, as in SNS.

*The weight.* ``alpha`` trades the scale for a short command: where the level is
executable at scale 1 with ``qdd = (1 - t) q0``, the optimum is
``t = alpha^2 |q0|^2 / (1 + alpha^2 |q0|^2)``. The default
``alpha = sqrt(CASCADE_SCALE_BIAS) / B``, ``B = max(1, |box|)`` with ``|box|`` the norm of the
largest command the box holds, gives away at most ``CASCADE_SCALE_BIAS`` (3e-7) of scale for
a command inside the box, whatever the units of the problem. It is not smaller because the
Hessian ``diag(alpha I, 1/alpha)`` has the condition number ``1/alpha^2`` (about 1e8 here),
beyond which the first-order and interior-point backends stop early or call feasible
levels infeasible (measured on the random set by scripts/agreement_table.py).

*Freezing.* Level i is frozen at ``s_i' = 1`` when ``s_i >= 1 - QP_FREEZE_BACKOFF``, else
at ``s_i' = s_i - QP_FREEZE_BACKOFF``, as an exact equality by default
(``freeze="inequality"``: the two-sided inequality of hierarchy.py). At its largest
scale a level limited by the box is an LP vertex: the command is unique, and whether a
level below is then feasible would be decided by each backend's round-off. Backing off by
``QP_FREEZE_BACKOFF`` (5e-7, above the scale bias and the backends' accuracy) leaves the
levels below a feasible set of that size, so that every backend decides as the exact
answer does; a level executable at scale 1 (one whose scale is within the back-off of 1)
is held at 1, where its feasible set has an interior. ``Solution.scales`` are read from the
final command (hierarchy.fitted_scale): a frozen level reports the scale it is executed
at.

*Exact form* (``exact=True``), per level: first the largest scale,
``min t + eps/2 |(qdd, t)|^2`` (``eps = EXACT_REGULARIZATION``: an LP made strictly convex so
that every backend takes it), then the smallest command at that scale,
``min 1/2 (|qdd|^2 / B^2 + eps t^2)`` with ``t`` held in the certified interval. The scale is
*certified*, not trusted (certificates.py):

- from above, by LP weak duality: for any multipliers ``y`` of the equalities and
  ``z >= 0`` of the inequalities, ``t >= -b^T y - h^T z + sum_j min(r_j lb_j, r_j ub_j)``,
  ``r = e_t + A^T y + G^T z`` (every variable is boxed), evaluated with the multipliers the
  backend returned (both sign conventions tried);
- from below, by a command that satisfies the level's constraints to
  ``CERTIFIED_FEASIBILITY``;
- an infeasible level by the same bound without ``e_t`` (a Farkas certificate) being
  positive with the relative margin ``CERTIFIED_FEASIBILITY``; the multipliers of a backend
  that stopped early (iteration limit, numerical error) are tried too, they often diverge
  along such a certificate.

A level is accepted when the two bounds are within ``CERTIFIED_SCALE_GAP``; otherwise the
next backend is tried, the one asked for first, then :data:`CERTIFYING_BACKENDS` in order.
The exact form freezes with the first back-off of ``EXACT_FREEZE_BACKOFFS`` (0 first) with
which every level is certified: its answer tends to the exact lexicographic one as the
back-off goes to 0 (with a back-off of 5e-7, SNS came out above it by up to 2e-6 on lower
levels, the sensitivity of a lower level's scale to a higher level's being large near
vertices). A level no backend certifies with any back-off is ``failed``.
``extras["levels"][k]`` says which backend certified the level, its scale interval and every
attempt; ``extras["backoff"]`` the back-off used. :func:`reference_solution` is this exact
cascade on :data:`REFERENCE_BACKEND`, the "best certified answer" every method of the
benchmark is compared with.
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import MethodError
from ...problem import Problem, Task
from ...solution import Solution
from ...tolerances import (
    CASCADE_SCALE_BIAS,
    CERTIFIED_FEASIBILITY,
    CERTIFIED_SCALE_GAP,
    EXACT_FREEZE_BACKOFFS,
    EXACT_REGULARIZATION,
    QP_ACCURACY,
    QP_FREEZE_BACKOFF,
    QP_FREEZE_WIDTH,
    QP_TIME_LIMIT,
)
from ..registry import Stopwatch, register
from .backends import check_backend, check_time_limit, installed_backends, solve_level_qp
from .certificates import dual_bound, farkas_margin, violation
from .hierarchy import (
    Freezing,
    Frozen,
    LevelForm,
    LevelOutcome,
    extended_bounds,
    level_info,
    level_qp,
    previous_solution,
    solve_hierarchy,
    solve_one_qp_per_level,
)

#: The backend of :func:`reference_solution`, and the order in which the exact cascade
#: falls back to the others when a level is not certified.
REFERENCE_BACKEND = "clarabel"
CERTIFYING_BACKENDS = ("clarabel", "piqp", "proxqp", "daqp", "quadprog", "osqp")


def box_size(problem: Problem) -> float:
    """``B = max(1, |box|)``, ``|box|`` the norm of the largest command the box holds."""
    largest = np.maximum(-problem.lower, problem.upper)  # max(|lower|, |upper|), as lower <= upper
    return max(1.0, math.sqrt(float(largest @ largest)))


def cascade_alpha(problem: Problem) -> float:
    """The default weight, ``sqrt(CASCADE_SCALE_BIAS) / B`` (module docstring)."""
    return math.sqrt(CASCADE_SCALE_BIAS) / box_size(problem)


def frozen_target(task: Task, t: float, backoff: float) -> np.ndarray:
    """The value ``J_k qdd`` is frozen at for the levels below: ``s' xdd_k - drift_k``, with
    ``s = 1 - t`` and ``s' = 1`` when ``s >= 1 - backoff``, else ``max(0, s - backoff)``
    (module docstring, "Freezing")."""
    s = 1.0 - t
    frozen = 1.0 if s >= 1.0 - backoff else max(0.0, s - backoff)
    return frozen * task.xdd - task.drift


def _guess(task: Task, qdd: np.ndarray, scale: float) -> np.ndarray:
    """The warm start ``(qdd, t)`` from a previous command and scale."""
    return np.append(qdd, 1.0 - scale)


def _t_bounds(problem: Problem, lo: float = 0.0, hi: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The bounds of ``(qdd, t)``: the box, ``lo <= t <= hi``."""
    return extended_bounds(problem, np.array([lo]), np.array([hi]))


def cascade_form(problem: Problem, alpha: float) -> LevelForm:
    """The level QP of the (non-exact) cascade with weight ``alpha`` (its cost and bounds are
    the same at every level of ``problem``)."""
    bounds, P, q = _t_bounds(problem), np.diag([alpha] * problem.n + [1.0 / alpha]), np.zeros(problem.n + 1)

    def build(problem: Problem, task: Task):
        return task.xdd[:, None], bounds, P, q

    return LevelForm(build=build, target=lambda task, x: frozen_target(task, x[-1], QP_FREEZE_BACKOFF), guess=_guess)


def _exact_attempt(problem: Problem, task: Task, frozen: Frozen, backend: str, guess, backoff, time_limit):
    """Both stages of one exact level with one backend; returns ``(outcome, reason)`` where
    ``reason`` is None when the outcome is certified."""
    n = problem.n
    e_t = np.append(np.zeros(n), 1.0)
    E = task.xdd[:, None]
    with Stopwatch() as sw:
        first = level_qp(task, frozen, E, _t_bounds(problem), EXACT_REGULARIZATION * np.eye(n + 1), e_t)
    r1 = solve_level_qp(first, backend, time_limit, guess)
    outcome = LevelOutcome(r1.status, solve_time=r1.solve_time, build_time=sw.seconds + r1.build_time,
                           info=level_info(r1, backend))
    if r1.status != "optimal":
        margin = np.inf if first.infeasible else farkas_margin(first, r1.y, r1.z)
        if margin > CERTIFIED_FEASIBILITY:
            outcome.status = "infeasible"
            return outcome, None
        return outcome, f"largest scale: {r1.status} ({r1.raw_status}), Farkas margin {margin:.3g}"
    bad = violation(first, r1.x)
    if bad > CERTIFIED_FEASIBILITY:
        return outcome, f"largest scale: the command violates the constraints by {bad:.3g}"
    t_hi = float(np.clip(r1.x[n], 0.0, 1.0))
    t_lo = float(np.clip(dual_bound(first, e_t, r1.y, r1.z), 0.0, t_hi))
    if t_hi - t_lo > CERTIFIED_SCALE_GAP:
        return outcome, f"largest scale: duality gap {t_hi - t_lo:.3g} on the scale"
    with Stopwatch() as sw:
        P = np.diag(np.append(np.full(n, 1.0 / box_size(problem) ** 2), EXACT_REGULARIZATION))
        second = level_qp(task, frozen, E, _t_bounds(problem, t_lo, t_hi), P, np.zeros(n + 1))
    r2 = solve_level_qp(second, backend, time_limit, r1.x)
    outcome.solve_time += r2.solve_time
    outcome.build_time += sw.seconds + r2.build_time
    outcome.status = r2.status
    outcome.info.update(raw_status=r2.raw_status, solve_time=outcome.solve_time, scale_interval=(1 - t_hi, 1 - t_lo))
    if r2.status != "optimal":
        return outcome, f"smallest command: {r2.status} ({r2.raw_status})"
    bad = violation(second, r2.x)
    if bad > CERTIFIED_FEASIBILITY:
        return outcome, f"smallest command: violates the constraints by {bad:.3g}"
    outcome.qdd, outcome.target = r2.x[:n], frozen_target(task, r2.x[n], backoff)
    return outcome, None


def solve_exact(
    problem: Problem,
    backend: str,
    freezing: Freezing,
    time_limit: float,
    warm_start: Solution | None,
) -> Solution:
    """The exact cascade with certificates, fallback and back-off (module docstring)."""
    check_backend(backend)
    check_time_limit(time_limit)
    previous = previous_solution(problem, warm_start)
    order = [backend] + [b for b in CERTIFYING_BACKENDS if b != backend and b in installed_backends()]
    tried, solve_time, build_time = [], 0.0, 0.0
    for backoff in EXACT_FREEZE_BACKOFFS:
        solution = _exact_hierarchy(problem, order, backoff, freezing, time_limit, previous)
        tried.append(backoff)
        solve_time += solution.solve_time
        build_time += solution.extras["build_time"]
        if solution.status != "failed":
            break
    solution.solve_time = solve_time  # every back-off tried counts
    solution.extras.update(backend=backend, exact=True, backoffs_tried=tried, build_time=build_time)
    return solution


def _exact_hierarchy(problem, order, backoff, freezing, time_limit, previous) -> Solution:
    """The exact cascade with one back-off: each level certified by the first backend of
    ``order`` that can, or ``failed``."""

    def solve_level(k: int, task: Task, frozen: Frozen) -> LevelOutcome:
        guess = None if previous is None else _guess(task, previous.qdd, previous.scales[k])
        attempts, solve_time, build_time = [], 0.0, 0.0
        for name in order:
            outcome, reason = _exact_attempt(problem, task, frozen, name, guess, backoff, time_limit)
            solve_time += outcome.solve_time
            build_time += outcome.build_time
            attempts.append({"backend": name, "status": outcome.status, "reason": reason})
            if reason is None:
                outcome.solve_time, outcome.build_time = solve_time, build_time
                outcome.info.update(certified=True, attempts=attempts)
                return outcome
        return LevelOutcome("failed", solve_time=solve_time, build_time=build_time,
                            info={"backend": None, "certified": False, "attempts": attempts})

    extras = {"warm_start": previous is not None, "backoff": backoff}
    return solve_hierarchy(problem, solve_level, freezing, f"qp-cascade[{order[0]},exact]", extras)


@register("qp-cascade", aim="direction", keeps_box=True, accuracy=QP_ACCURACY, prepare=installed_backends)
def solve_qp_cascade(
    problem: Problem,
    backend: str = "proxqp",
    exact: bool = False,
    alpha: float | None = None,
    freeze: str = "equality",
    freeze_width: float = QP_FREEZE_WIDTH,
    time_limit: float = QP_TIME_LIMIT,
    warm_start: Solution | None = None,
) -> Solution:
    """Lexicographic cascade of QPs with slack-based scaling (module docstring).

    Parameters
    ----------
    backend : one of :data:`~sns_vs_qp.methods.qp.backends.BACKENDS` (qpsolvers name).
    exact : the certified two-stage form (largest scale, then smallest command).
    alpha : the weight of the cost; default :func:`cascade_alpha`; not with ``exact``.
    freeze : ``"inequality"`` (two-sided, relative half-width ``freeze_width``) or
        ``"equality"``: how the levels above are held.
    time_limit : seconds per backend solve, passed to the backends that have a time limit
        (osqp, clarabel, daqp); a solve stopped there is a ``timeout`` level. No hard limit:
        see ``sns_vs_qp.benchmark.isolation.isolated_call``.
    warm_start : a previous :class:`Solution` of a problem of the same shape; its command
        and scales start the backends that take a warm start (proxqp, osqp, daqp).
    """
    freezing = Freezing(freeze, freeze_width)
    if exact:
        if alpha is not None:
            raise MethodError("alpha: the exact cascade has no weight (it maximises the scale first)")
        return solve_exact(problem, backend, freezing, time_limit, warm_start)
    alpha = cascade_alpha(problem) if alpha is None else alpha
    if not alpha > 0.0:
        raise MethodError(f"alpha: must be > 0, got {alpha}")
    solution = solve_one_qp_per_level(
        problem, cascade_form(problem, alpha), backend, freezing, time_limit, warm_start, f"qp-cascade[{backend}]"
    )
    solution.extras["alpha"] = alpha
    return solution


def reference_solution(problem: Problem) -> Solution:
    """The best certified answer: the exact cascade on :data:`REFERENCE_BACKEND`, falling
    back through :data:`CERTIFYING_BACKENDS` level by level (module docstring).

    The same as ``solve(problem, "qp-cascade", backend=REFERENCE_BACKEND, exact=True)``.
    Its status is ``failed`` only if some level could not be certified with any backend and
    back-off; ``extras["levels"][k]["certified"]`` and ``["scale_interval"]`` say how sure
    each level is, :func:`comparable_levels` on which levels other methods compare with it.
    """
    return solve_qp_cascade(problem, backend=REFERENCE_BACKEND, exact=True)


def comparable_levels(problem: Problem) -> int:
    """How many levels, from the top, compare with :func:`reference_solution` for any method:
    up to the first configuration-space level (``J = I``, eq. 11) under a task level.

    There the methods answer different questions: SNS executes the part of ``qdd_CS`` left
    in the null space of the levels above (Algorithm 4), least squares the nearest command,
    while the cascade asks ``qdd + drift = s xdd_CS`` exactly, infeasible under any task
    level unless the stack happens to be consistent.
    """
    return next((k for k, t in enumerate(problem.tasks) if k > 0 and t.is_configuration_space), problem.levels)

