"""``qp-cascade``: the lexicographic cascade of QPs with slack-based scaling, and its exact
form, the reference answer of the metrics (docs/qp.md, *qp-cascade*).

Level k, in unit size (unit_size.py) and the null space of the levels above (level_qp.py),
over ``(u, sigma)``, the scale ``s_k = kappa_k sigma`` (``kappa_k``: unit_size.Level)::

    minimize    -sigma + alpha/2 (|x|^2 + sigma^2),   x = x_{k-1} + Z u
    subject to  J_k x - kappa_k sigma xdd_k = g_k     i.e. J_k qdd + drift_k = s_k xdd_k (eq. 1)
                the box (eq. 7),  0 <= sigma <= 1 / kappa_k

The scale multiplies ``xdd_k`` only: the direction of the task is kept and the drift always
compensated, as in SNS. Levels are frozen as in level_loop.py; ``Solution.scales`` are read
from the final command (answer.fitted_scale). :func:`cascade_form` is this QP, why its cost
is linear in ``sigma``; :func:`solve_exact` the exact form, certified level by level.
"""
from __future__ import annotations

import functools
import time

import numpy as np

from ...errors import MethodError
from ...problem import Problem
from ...solution import Solution
from ...tolerances import (
    CASCADE_ALPHA,
    CERTIFIED_FEASIBILITY,
    CERTIFIED_SCALE_GAP,
    EXACT_REGULARIZATION,
    QP_ACCURACY,
    QP_TIME_LIMIT,
)
from ..registry import register
from .backends import check_backend, check_time_limit, installed_backends, solve_level_qp
from .certificates import dual_bound, proved_infeasible, violation
from .frozen import Frozen, pinned_joints
from .level_loop import LevelOutcome, level_info, previous_solution, solve_hierarchy, warm_guess
from .level_qp import level_qp
from .one_qp_per_level import LevelForm, solve_one_qp_per_level
from .unit_size import Level, UnitProblem

#: The backend of :func:`reference_solution`.
REFERENCE_BACKEND = "clarabel"
#: The order in which the exact cascade falls back to the other backends when a level is
#: not certified.
CERTIFYING_BACKENDS = ("clarabel", "piqp", "proxqp", "daqp", "quadprog", "osqp")

def _scale_bounds(level: Level, low: float = 0.0, high: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The bounds of ``sigma = s / kappa``: ``[low, high]``, by default ``[0, 1 / kappa]``."""
    return np.array([low]), np.array([1.0 / level.kappa if high is None else high])


def _sigma_guess(level: Level, x: np.ndarray, scale: float) -> np.ndarray:
    """The warm start of ``sigma`` from a previous scale."""
    return np.array([scale / level.kappa])


def _scale_column(level: Level) -> np.ndarray:
    """``E = -kappa xdd``: the rows ``J x - kappa sigma xdd = g``."""
    return -level.kappa * level.xdd[:, None]


@functools.lru_cache(maxsize=32)
def cascade_form(alpha: float) -> LevelForm:
    """The level QP of the (non-exact) cascade with regularisation ``alpha`` (module docstring).

    ``sigma`` enters the cost linearly: an exact penalty. With ``phi(sigma)``, half the
    smallest ``|x|^2`` at ``sigma``, the optimum is the largest ``sigma*`` itself whenever
    ``alpha (phi'(sigma*) + sigma*) < 1``, and ``x`` is then the shortest command at that
    scale: no scale is given away for a shorter command, as a quadratic penalty would. The
    regularisation ``alpha`` (``CASCADE_ALPHA``, 1e-5) makes the Hessian ``alpha I``
    (condition number 1, which every backend takes), picks the shortest command, and leaves
    the cost of size 1 so that the backends' absolute duality-gap tolerance means the same
    at every level. Made once per ``alpha`` (its arrays read only).
    """
    q_sigma, P_sigma = -np.ones(1), np.array([[alpha]])
    q_sigma.flags.writeable = P_sigma.flags.writeable = False

    def build(level: Level):
        return level.g, alpha, _scale_column(level), P_sigma, q_sigma, *_scale_bounds(level)

    return LevelForm(build=build, guess=_sigma_guess)


def _exact_attempt(level: Level, frozen: Frozen, backend: str, guess, time_limit):
    """Both stages of one exact level with one backend; returns ``(outcome, reason)`` where
    ``reason`` is None when the outcome is certified."""
    d, kappa = frozen.dimension, level.kappa
    minus_sigma = np.zeros(d + 1)
    minus_sigma[d] = -1.0
    E, eps = _scale_column(level), np.array([[EXACT_REGULARIZATION]])
    start = time.perf_counter()
    first = level_qp(level, frozen, level.g, EXACT_REGULARIZATION, E, eps, minus_sigma[d:], *_scale_bounds(level))
    built = time.perf_counter() - start
    r1 = solve_level_qp(first, backend, time_limit, guess)
    outcome = LevelOutcome(r1.status, solve_time=r1.solve_time, build_time=built + r1.build_time,
                           info=level_info(r1, backend))
    if r1.status != "optimal":
        if proved_infeasible(first, r1):
            outcome.status = "infeasible"
            return outcome, None
        return outcome, f"largest scale: {r1.status} ({r1.raw_status}), no Farkas certificate"
    assert r1.x is not None  # an optimal result has its x (BackendResult)
    bad = violation(first, r1.x)
    if bad > CERTIFIED_FEASIBILITY:
        return outcome, f"largest scale: the command violates the constraints by {bad:.3g}"
    sigma_lo = float(np.clip(r1.x[d], 0.0, 1.0 / kappa))
    sigma_hi = float(np.clip(-dual_bound(first, minus_sigma, r1.y, r1.z, r1.z_g), sigma_lo, 1.0 / kappa))
    if kappa * (sigma_hi - sigma_lo) > CERTIFIED_SCALE_GAP:
        return outcome, f"largest scale: duality gap {kappa * (sigma_hi - sigma_lo):.3g} on the scale"
    start = time.perf_counter()
    second = level_qp(level, frozen, level.g, 1.0, E, eps, np.zeros(1), *_scale_bounds(level, sigma_lo, sigma_hi))
    built = time.perf_counter() - start
    r2 = solve_level_qp(second, backend, time_limit, r1.x)
    outcome.solve_time += r2.solve_time
    outcome.build_time += built + r2.build_time
    outcome.status = r2.status
    outcome.info.update(raw_status=r2.raw_status, solve_time=outcome.solve_time,
                        scale_interval=(kappa * sigma_lo, kappa * sigma_hi))
    if r2.status != "optimal":
        return outcome, f"smallest command: {r2.status} ({r2.raw_status})"
    assert r2.x is not None  # an optimal result has its x (BackendResult)
    bad = violation(second, r2.x)
    if bad > CERTIFIED_FEASIBILITY:
        return outcome, f"smallest command: violates the constraints by {bad:.3g}"
    outcome.x = frozen.to_x(r2.x[:d])
    outcome.pinned = pinned_joints(r1, frozen)  # of the largest scale, an LP's
    return outcome, None


def solve_exact(problem: Problem, backend: str, time_limit: float, warm_start: Solution | None) -> Solution:
    """The exact cascade with certificates and fallback: each level certified by the first
    backend of the order that can, or ``failed``.

    Per level (:func:`_exact_attempt`): first the largest scale,
    ``min -sigma + eps/2 (|x|^2 + sigma^2)`` (``eps = EXACT_REGULARIZATION``: an LP made
    strictly convex so that every backend takes it), then the shortest command at that
    scale, ``min 1/2 (|x|^2 + eps sigma^2)`` with ``sigma`` held in the certified interval.
    The scale is *certified*, not trusted (certificates.py):

    - from above, by LP weak duality: the multipliers the backend returned give a lower
      bound on ``min -sigma`` (certificates.dual_bound; every variable is bounded, both sign
      conventions tried);
    - from below, by a command that satisfies the level's constraints to
      ``CERTIFIED_FEASIBILITY``;
    - an infeasible level by the same bound without the cost (a Farkas certificate) being
      positive with the relative margin ``CERTIFIED_FEASIBILITY``; the multipliers of a
      backend that stopped early (iteration limit, numerical error) are tried too, they
      often diverge along such a certificate.

    A level is accepted when the two bounds are within ``CERTIFIED_SCALE_GAP``; otherwise the
    next backend is tried, the one asked for first, then :data:`CERTIFYING_BACKENDS` in
    order. A level no backend certifies is ``failed`` (and frozen as any level not executed).
    ``extras["levels"][k]`` says which backend certified the level, its scale interval and
    every attempt. :func:`reference_solution` is this exact cascade on
    :data:`REFERENCE_BACKEND`, the "best certified answer" every method of the benchmark is
    compared with.
    """
    check_backend(backend)
    check_time_limit(time_limit)
    previous = previous_solution(problem, warm_start)
    order = [backend] + [b for b in CERTIFYING_BACKENDS if b != backend and b in installed_backends()]
    unit = UnitProblem(problem)
    x_previous = None if previous is None else unit.unit(previous.qdd)

    def solve_level(k: int, level: Level, frozen: Frozen) -> LevelOutcome:
        guess = None
        if x_previous is not None:
            assert previous is not None  # x_previous is its command
            guess = warm_guess(frozen, x_previous, _sigma_guess(level, x_previous, previous.scales[k]))
        attempts, solve_time, build_time = [], 0.0, 0.0
        for name in order:
            outcome, reason = _exact_attempt(level, frozen, name, guess, time_limit)
            solve_time += outcome.solve_time
            build_time += outcome.build_time
            attempts.append({"backend": name, "status": outcome.status, "reason": reason})
            if reason is None:
                outcome.solve_time, outcome.build_time = solve_time, build_time
                outcome.info.update(certified=True, attempts=attempts)
                return outcome
        return LevelOutcome("failed", solve_time=solve_time, build_time=build_time,
                            info={"backend": None, "certified": False, "attempts": attempts})

    extras = {"backend": backend, "exact": True, "warm_start": previous is not None}
    return solve_hierarchy(unit, solve_level, f"qp-cascade[{backend},exact]", extras)


@register("qp-cascade", aim="direction", keeps_box=True, accuracy=QP_ACCURACY, prepare=installed_backends,
          takes_rows=True)
def solve_qp_cascade(
    problem: Problem,
    backend: str = "proxqp",
    exact: bool = False,
    alpha: float | None = None,
    time_limit: float = QP_TIME_LIMIT,
    warm_start: Solution | None = None,
) -> Solution:
    """Lexicographic cascade of QPs with slack-based scaling (module docstring).

    Parameters
    ----------
    backend : one of :data:`~sns_vs_qp.methods.qp.backends.table.BACKENDS` (qpsolvers name).
    exact : the certified two-stage form (largest scale, then shortest command).
    alpha : the regularisation of the cost, in (0, 1); default ``CASCADE_ALPHA``; not with ``exact``.
    time_limit : seconds per backend solve, passed to the backends that have a time limit
        (osqp, clarabel, daqp); a solve stopped there is a ``timeout`` level. No hard limit:
        see ``sns_vs_qp.benchmark.isolation.isolated_call``.
    warm_start : a previous :class:`~sns_vs_qp.solution.Solution` of a problem of the same
        shape; its command and scales start the backends that take a warm start (proxqp,
        osqp, daqp).
    """
    if exact:
        if alpha is not None:
            raise MethodError("alpha: the exact cascade has no weight (it maximises the scale first)")
        return solve_exact(problem, backend, time_limit, warm_start)
    alpha = CASCADE_ALPHA if alpha is None else alpha
    if not 0.0 < alpha < 1.0:
        raise MethodError(f"alpha: must be in (0, 1), got {alpha}")
    solution = solve_one_qp_per_level(problem, cascade_form(alpha), backend, time_limit, warm_start,
                                      f"qp-cascade[{backend}]")
    solution.extras["alpha"] = alpha
    return solution


def reference_solution(problem: Problem) -> Solution:
    """The best certified answer: the exact cascade on :data:`REFERENCE_BACKEND`, falling
    back through :data:`CERTIFYING_BACKENDS` level by level (:func:`solve_exact`).

    The same as ``solve(problem, "qp-cascade", backend=REFERENCE_BACKEND, exact=True)``.
    Its status is ``failed`` only if some level could not be certified with any backend;
    ``extras["levels"][k]["certified"]`` and ``["scale_interval"]`` say how sure each level
    is, :func:`comparable_levels` on which levels other methods compare with it.
    """
    return solve_qp_cascade(problem, backend=REFERENCE_BACKEND, exact=True)


def comparable_levels(problem: Problem, reference: Solution | None = None) -> int:
    """How many levels, from the top, compare with :func:`reference_solution` for any method:
    up to the first configuration-space level (``J = I``, eq. 11) under a task level and,
    given the ``reference``, up to its first level not executed (scale 0), that level included.

    At a configuration-space level the methods answer different questions: SNS executes the
    part of ``qdd_CS`` left in the null space of the levels above (Algorithm 4), least
    squares the nearest command, while the cascade asks ``qdd + drift = s xdd_CS`` exactly,
    infeasible under any task level unless the stack happens to be consistent.

    Below a level not executed the largest scales are not a property of the problem: the
    level keeps ``J_k qdd`` at its value at the command after the levels above (priority,
    eq. (3)), and that value depends on which of their optimal commands was chosen (the
    reference picks the shortest, SNS another). Every level down to the first one not
    executed is determined by the scales above it, so the reference is the lexicographic
    optimum there, and only there.
    """
    k = next((k for k, t in enumerate(problem.tasks) if k > 0 and t.is_configuration_space), problem.levels)
    if reference is not None:
        not_executed = np.flatnonzero(reference.scales == 0.0)
        k = min(k, int(not_executed[0]) + 1) if len(not_executed) else k
    return k
