"""The lexicographic level loop shared by ``qp-cascade`` and ``qp-lexls`` (DESIGN.md,
"The QP cascade").

Level k is one QP (or, for the exact cascade, two) over ``x = (qdd, v)``: ``qdd`` the
command, ``v`` the level's own variables (the cascade's ``t``, the least-squares slack
``w``), with

    J_k qdd + E_k v = xdd_k - drift_k                 the level's task (eq. 1)
    J_i qdd = target_i              for every i < k   the levels above, frozen
    lower <= qdd <= upper                             the box (eq. 7)

A level that is solved is frozen at its ``target`` for the levels below; a level that is
infeasible, fails or times out gets scale 0 and freezes nothing. Freezing is an exact
equality (the default) or, with ``freeze="inequality"``, the two-sided inequality
``|J_i qdd - target_i| <= width_i``, ``width_i = freeze_width * max(1, |target_i|_inf)``,
recorded in ``Solution.extras["freeze"]``. Exact equalities stack into a rank-deficient
system on degenerate levels (a configuration-space level under a task level: ``I`` under
``J_i``), which some backends refuse even when it is consistent; every level QP is
therefore presolved (:func:`independent_equalities`) to independent equality rows, or to
a proof that they are inconsistent. The two-sided inequality avoids the dependent rows
too, but its thin slab of parallel rows costs the iterative backends more than it gives
(measured on the random set: README, "QP backends").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from ...errors import MethodError
from ...problem import Problem, Task
from ...solution import Solution, status_from_scales
from ...tolerances import AGREE_TOL, CERTIFIED_FEASIBILITY, QP_EPS_ABS, RANK_RTOL
from ..registry import Stopwatch
from .backends import (
    BackendResult,
    LevelQP,
    WorkerLost,
    check_backend,
    check_time_limit,
    run_watched,
    solve_level_qp,
    watchdog_grace,
)
from .certificates import farkas_margin

FREEZE_MODES = ("inequality", "equality")


@dataclass(frozen=True)
class Freezing:
    """How the levels above are held: ``mode`` one of :data:`FREEZE_MODES`, ``width`` the
    relative half-width of the inequality (unused for ``equality``)."""

    mode: str
    width: float

    def __post_init__(self) -> None:
        if self.mode not in FREEZE_MODES:
            raise MethodError(f"freeze: {self.mode!r} is not one of {FREEZE_MODES}")
        if not self.width >= 0.0:
            raise MethodError(f"freeze_width: must be >= 0, got {self.width}")

    def half_width(self, target: np.ndarray) -> float:
        """The absolute half-width for a level frozen at ``target``."""
        return 0.0 if self.mode == "equality" else self.width * max(1.0, float(np.max(np.abs(target))))


@dataclass
class Frozen:
    """The levels solved so far: their Jacobians, targets and half-widths, stacked."""

    n: int
    J: np.ndarray = field(init=False)
    target: np.ndarray = field(init=False)
    width: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.J, self.target, self.width = np.zeros((0, self.n)), np.zeros(0), np.zeros(0)

    def add(self, J: np.ndarray, target: np.ndarray, half_width: float) -> None:
        self.J = np.vstack([self.J, J])
        self.target = np.concatenate([self.target, target])
        self.width = np.concatenate([self.width, np.full(len(target), half_width)])


def level_qp(
    problem: Problem,
    task: Task,
    frozen: Frozen,
    E: np.ndarray,
    v_bounds: tuple[np.ndarray, np.ndarray],
    P: np.ndarray,
    q: np.ndarray,
) -> LevelQP:
    """The QP of one level over ``x = (qdd, v)`` (module docstring), cost ``1/2 x^T P x + q^T x``.

    Frozen rows of width 0 are equalities, the others the two-sided inequality
    ``target - width <= J_i qdd <= target + width``.
    """
    p = E.shape[1]
    pad = np.zeros((len(frozen.target), p))
    A = np.hstack([task.J, E])
    b = task.xdd - task.drift
    exact = frozen.width == 0.0
    Jf = np.hstack([frozen.J, pad])
    A = np.vstack([A, Jf[exact]])
    b = np.concatenate([b, frozen.target[exact]])
    G = np.vstack([Jf[~exact], -Jf[~exact]])
    h = np.concatenate([frozen.target[~exact] + frozen.width[~exact], frozen.width[~exact] - frozen.target[~exact]])
    lb = np.concatenate([problem.lower, v_bounds[0]])
    ub = np.concatenate([problem.upper, v_bounds[1]])
    return independent_equalities(
        LevelQP(P=P, q=q, A=A, b=b, G=G if len(G) else None, h=h if len(h) else None, lb=lb, ub=ub)
    )


def independent_equalities(qp: LevelQP) -> LevelQP:
    """The presolve: ``A x = b`` reduced to independent rows, ``S_r V_r^T x = U_r^T b`` from
    the SVD ``A = U S V^T`` (rank with RANK_RTOL).

    Dependent rows come from a level whose task repeats the levels above (a
    configuration-space level under a task level: ``I`` and ``J_i`` stacked), which some
    backends refuse even when they are consistent. When the dropped part of ``b``,
    ``u = U_0 U_0^T b``, exceeds QP_EPS_ABS * max(1, |b|) and ``-u`` is a Farkas
    certificate (qp_certificates.farkas_margin), the rows are inconsistent: the QP is
    marked ``infeasible`` and no backend is called.
    """
    U, sigma, Vt = np.linalg.svd(qp.A)
    rank = int(np.count_nonzero(sigma > RANK_RTOL * max(1.0, sigma[0])))
    if rank == len(qp.A):
        return qp
    u = U[:, rank:] @ (U[:, rank:].T @ qp.b)
    inconsistent = np.max(np.abs(u)) > QP_EPS_ABS * max(1.0, np.max(np.abs(qp.b)))
    return replace(
        qp,
        A=sigma[:rank, None] * Vt[:rank],
        b=U[:, :rank].T @ qp.b,
        infeasible=bool(inconsistent and farkas_margin(qp, u, None) > CERTIFIED_FEASIBILITY),
    )


@dataclass
class LevelOutcome:
    """One level's result: ``qdd`` and ``target`` are meaningful when ``status == "optimal"``;
    ``info`` goes to ``Solution.extras["levels"][k]``."""

    status: str
    qdd: np.ndarray | None = None
    target: np.ndarray | None = None
    solve_time: float = 0.0
    build_time: float = 0.0
    info: dict = field(default_factory=dict)


def fitted_scale(task: Task, qdd: np.ndarray) -> float:
    """The scale the command executes: ``s = <J qdd + drift, xdd> / |xdd|^2`` clipped to
    [0, 1], the component of the achieved task acceleration along the desired one (eq. 1);
    1 when ``xdd = 0``. Exact for the cascade, whose command keeps the direction."""
    norm2 = float(task.xdd @ task.xdd)
    if norm2 == 0.0:
        return 1.0
    return float(np.clip((task.J @ qdd + task.drift) @ task.xdd / norm2, 0.0, 1.0))


def snapped_status(scales: np.ndarray, level_statuses: list[str]) -> str:
    """``timeout`` or ``failed`` when a level was, else the status of the scales, a scale
    within ``AGREE_TOL`` of 1 counting as 1 (a QP answers to its accuracy; the scales
    themselves are reported as solved)."""
    for status in ("timeout", "failed"):
        if status in level_statuses:
            return status
    return status_from_scales(np.where(scales >= 1.0 - AGREE_TOL, 1.0, scales))


def solve_hierarchy(
    problem: Problem,
    solve_level: Callable[[int, Task, Frozen], LevelOutcome],
    freezing: Freezing,
    method: str,
    extras: dict,
) -> Solution:
    """Run ``solve_level(k, task, frozen)`` level by level, freezing each solved level (module docstring).

    The command is the one of the last level solved; with none solved, the point of the
    box nearest to 0 (as ``sns`` does). The scale of a solved level is read from that
    command by :func:`fitted_scale` (what is executed, the levels below included); a level
    not solved has scale 0. ``Solution.solve_time`` is the sum of the backends'
    own times, ``extras["build_time"]`` the sum of the time spent building their matrices;
    the status is :func:`snapped_status`. ``level_qdd[k]`` is the command after
    level k, the answer to the stack cut after k (the levels below never change it).
    """
    frozen = Frozen(problem.n)
    qdd = np.clip(np.zeros(problem.n), problem.lower, problem.upper)
    solved = np.zeros(problem.levels, dtype=bool)
    levels, solve_time, build_time = [], 0.0, 0.0
    level_qdd = np.empty((problem.levels, problem.n))
    for k, task in enumerate(problem.tasks):
        outcome = solve_level(k, task, frozen)
        if outcome.status == "optimal":
            qdd, solved[k] = outcome.qdd, True
            frozen.add(task.J, outcome.target, freezing.half_width(outcome.target))
        level_qdd[k] = qdd
        solve_time += outcome.solve_time
        build_time += outcome.build_time
        levels.append({"status": outcome.status, **outcome.info})
    scales = np.array([fitted_scale(task, qdd) if ok else 0.0 for task, ok in zip(problem.tasks, solved)])
    return Solution(
        qdd=qdd,
        scales=scales,
        status=snapped_status(scales, [level["status"] for level in levels]),
        method=method,
        solve_time=solve_time,
        level_qdd=level_qdd,
        extras={
            **extras,
            "build_time": build_time,
            "levels": levels,
            "freeze": {"mode": freezing.mode, "width": freezing.width, "half_widths": list(frozen.width)},
        },
    )


@dataclass(frozen=True)
class LevelForm:
    """A one-QP-per-level formulation: what the cascade and the least squares differ in.

    ``build(problem, task)`` gives ``(E, v_bounds, P, q)`` for :func:`level_qp`;
    ``target(task, x)`` the value ``J_k qdd`` is frozen at, from a solution ``x = (qdd, v)``;
    ``guess(task, qdd, scale)`` the warm start ``x`` from a previous command and scale.
    """

    build: Callable[[Problem, Task], tuple]
    target: Callable[[Task, np.ndarray], np.ndarray]
    guess: Callable[[Task, np.ndarray, float], np.ndarray]


def previous_solution(problem: Problem, warm_start: Solution | None) -> Solution | None:
    """Check that a warm start fits ``problem`` (one command of n joints, one scale per level)."""
    if warm_start is None:
        return None
    if not isinstance(warm_start, Solution):
        raise MethodError(f"warm_start: expected a Solution, got {type(warm_start).__name__}")
    if warm_start.qdd.shape != (problem.n,) or warm_start.scales.shape != (problem.levels,):
        raise MethodError(
            f"warm_start: qdd {warm_start.qdd.shape} and scales {warm_start.scales.shape} do not fit "
            f"a problem of n = {problem.n} joints and {problem.levels} levels"
        )
    return warm_start


def level_info(result: BackendResult, backend: str) -> dict:
    """The per-level extras of one backend solve."""
    return {"backend": backend, "raw_status": result.raw_status, "solve_time": result.solve_time}


def solve_one_qp_per_level(
    problem: Problem,
    form: LevelForm,
    backend: str,
    freezing: Freezing,
    time_limit: float,
    warm_start: Solution | None,
    watchdog: bool,
    method: str,
) -> Solution:
    """The hierarchy where each level is one QP of ``form``, solved by ``backend``.
    ``extras["resolve"]`` holds what :func:`solve_again` needs."""
    spec = check_backend(backend)
    check_time_limit(time_limit)
    previous = previous_solution(problem, warm_start)
    asked = []

    def solve_level(k: int, task: Task, frozen: Frozen) -> LevelOutcome:
        with Stopwatch() as sw:
            qp = level_qp(problem, task, frozen, *form.build(problem, task))
            guess = None
            if previous is not None and spec.warm_start:
                guess = form.guess(task, previous.qdd, previous.scales[k])
        asked.append((qp, guess))
        result = solve_level_qp(qp, backend, time_limit, guess, watchdog)
        outcome = LevelOutcome(result.status, solve_time=result.solve_time, build_time=sw.seconds + result.build_time,
                               info=level_info(result, backend))
        if result.status == "optimal":
            outcome.qdd, outcome.target = result.x[: problem.n], form.target(task, result.x)
        return outcome

    extras = {"backend": backend, "warm_start": previous is not None and spec.warm_start,
              "resolve": (backend, time_limit, watchdog, asked)}
    return solve_hierarchy(problem, solve_level, freezing, method, extras)


def solve_again(solution: Solution, repeats: int, budget: float) -> list[float] | None:
    """The solve times of up to ``repeats`` more calls of the method that gave ``solution``:
    its level QPs (:func:`solve_one_qp_per_level`'s ``extras["resolve"]``) asked again of
    the same backend, which is what a new call does, for it builds the same QPs, without
    building them again (the benchmark's timing repeats); the repeats stop once they took
    ``budget`` seconds. In the watchdog's worker when the solution's solves were, all the
    repeats in one transfer; a worker lost on the way leaves no repeat. None for a solution
    of another kind."""
    if "resolve" not in solution.extras:
        return None
    backend, time_limit, watchdog, asked = solution.extras["resolve"]
    if not watchdog:
        return level_qp_times(backend, asked, time_limit, repeats, budget)
    try:
        deadline = repeats * len(asked) * (time_limit + watchdog_grace(backend))
        return run_watched(level_qp_times, (backend, asked, time_limit, repeats, budget), deadline)
    except WorkerLost:
        return []


def level_qp_times(backend: str, asked: list, time_limit: float, repeats: int, budget: float) -> list[float]:
    """Solve the level QPs ``asked`` (``(qp, guess)`` pairs) again, up to ``repeats`` times
    while the times so far add up to less than ``budget``: the summed ``solve_time`` of each
    round, in this process."""
    times: list[float] = []
    while len(times) < repeats and sum(times) < budget:
        times.append(sum(solve_level_qp(qp, backend, time_limit, guess, watchdog=False).solve_time
                         for qp, guess in asked))
    return times
