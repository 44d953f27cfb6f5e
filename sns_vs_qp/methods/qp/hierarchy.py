"""The lexicographic level loop shared by ``qp-cascade`` and ``qp-lexls``.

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
(measured on the random set by scripts/agreement_table.py).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ...errors import MethodError
from ...problem import Problem, Task
from ...solution import Solution, status_from_scales
from ...tolerances import AGREE_TOL, CERTIFIED_FEASIBILITY, FULL_RANK_MARGIN, QP_EPS_ABS, RANK_RTOL
from ..registry import Stopwatch
from .backends import BackendResult, LevelQP, check_backend, check_time_limit, solve_level_qp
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


class Frozen:
    """The levels solved so far: their Jacobians, targets and half-widths, in order."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.J: list[np.ndarray] = []
        self.target: list[np.ndarray] = []
        self.width: list[float] = []

    def add(self, J: np.ndarray, target: np.ndarray, half_width: float) -> None:
        self.J.append(J)
        self.target.append(target)
        self.width.append(half_width)

    @property
    def half_widths(self) -> list[float]:
        """The half-width of every frozen row, in order."""
        return [w for J, w in zip(self.J, self.width) for _ in range(len(J))]


def extended_bounds(problem: Problem, v_lower: np.ndarray, v_upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The bounds of ``x = (qdd, v)``: the box (eq. 7), then those of the level's own variables."""
    return np.concatenate([problem.lower, v_lower]), np.concatenate([problem.upper, v_upper])


def level_qp(
    task: Task,
    frozen: Frozen,
    E: np.ndarray,
    bounds: tuple[np.ndarray, np.ndarray],
    P: np.ndarray,
    q: np.ndarray,
) -> LevelQP:
    """The QP of one level over ``x = (qdd, v)`` (module docstring), cost ``1/2 x^T P x + q^T x``,
    ``bounds`` of :func:`extended_bounds`.

    The rows of ``A x = b`` are the level's task, then the frozen levels of width 0 in
    order; the frozen levels of positive width are the two-sided inequality
    ``target - width <= J_i qdd <= target + width``, rows ``G = [J_i; -J_i]`` of each in turn.
    """
    n, m = frozen.n, len(task.J)
    exact = [k for k, w in enumerate(frozen.width) if w == 0.0]
    A = np.zeros((m + sum(len(frozen.J[k]) for k in exact), n + E.shape[1]))
    A[:m, :n] = task.J
    A[:m, n:] = E
    row = m
    for k in exact:
        A[row : row + len(frozen.J[k]), :n] = frozen.J[k]
        row += len(frozen.J[k])
    b = np.concatenate([task.xdd - task.drift, *(frozen.target[k] for k in exact)])
    G = h = None
    if len(exact) < len(frozen.width):
        slabs = [k for k, w in enumerate(frozen.width) if w != 0.0]
        Jf = np.vstack([frozen.J[k] for k in slabs])
        target = np.concatenate([frozen.target[k] for k in slabs])
        width = np.concatenate([np.full(len(frozen.J[k]), frozen.width[k]) for k in slabs])
        G = np.zeros((2 * len(Jf), len(A[0])))
        G[: len(Jf), :n] = Jf
        G[len(Jf) :, :n] = -Jf
        h = np.concatenate([target + width, width - target])
    return independent_equalities(LevelQP(P=P, q=q, A=A, b=b, G=G, h=h, lb=bounds[0], ub=bounds[1]))


def independent_equalities(qp: LevelQP) -> LevelQP:
    """The presolve: ``A x = b`` reduced to independent rows, ``S_r V_r^T x = U_r^T b`` from
    the SVD ``A = U S V^T`` (rank with RANK_RTOL). Rows proved independent by the
    determinant of ``A A^T`` (FULL_RANK_MARGIN, the usual case) are kept without the SVD.

    Dependent rows come from a level whose task repeats the levels above (a
    configuration-space level under a task level: ``I`` and ``J_i`` stacked), which some
    backends refuse even when they are consistent. When the dropped part of ``b``,
    ``u = U_0 U_0^T b``, exceeds QP_EPS_ABS * max(1, |b|) and ``-u`` is a Farkas
    certificate (certificates.farkas_margin), the rows are inconsistent: the QP is
    marked ``infeasible`` and no backend is called.
    """
    gram = qp.A @ qp.A.T
    trace = float(gram.trace())
    if np.linalg.det(gram) > FULL_RANK_MARGIN * max(1.0, trace) * trace ** (len(gram) - 1):
        return qp
    U, sigma, Vt = np.linalg.svd(qp.A)
    rank = int(np.count_nonzero(sigma > RANK_RTOL * max(1.0, sigma[0])))
    if rank == len(qp.A):
        return qp
    u = U[:, rank:] @ (U[:, rank:].T @ qp.b)
    inconsistent = np.max(np.abs(u)) > QP_EPS_ABS * max(1.0, np.max(np.abs(qp.b)))
    infeasible = bool(inconsistent and farkas_margin(qp, u, None) > CERTIFIED_FEASIBILITY)
    return LevelQP(P=qp.P, q=qp.q, A=sigma[:rank, None] * Vt[:rank], b=U[:, :rank].T @ qp.b, G=qp.G, h=qp.h,
                   lb=qp.lb, ub=qp.ub, infeasible=infeasible)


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
    return min(max(float((task.J @ qdd + task.drift) @ task.xdd) / norm2, 0.0), 1.0)


def nearest_to_zero(problem: Problem) -> np.ndarray:
    """The point of the box nearest to 0, the command when no level is solved."""
    return np.minimum(np.maximum(problem.lower, 0.0), problem.upper)


def snapped_status(scales: np.ndarray, level_statuses: list[str]) -> str:
    """``timeout`` or ``failed`` when a level was, else the status of the scales, a scale
    within ``AGREE_TOL`` of 1 counting as 1 (a QP answers to its accuracy; the scales
    themselves are reported as solved)."""
    for status in ("timeout", "failed"):
        if status in level_statuses:
            return status
    return status_from_scales([1.0 if s >= 1.0 - AGREE_TOL else s for s in np.asarray(scales).tolist()])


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
    qdd = nearest_to_zero(problem)
    solved, levels, solve_time, build_time = [], [], 0.0, 0.0
    level_qdd = np.empty((problem.levels, problem.n))
    for k, task in enumerate(problem.tasks):
        outcome = solve_level(k, task, frozen)
        solved.append(outcome.status == "optimal")
        if solved[-1]:
            qdd = outcome.qdd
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
            "freeze": {"mode": freezing.mode, "width": freezing.width, "half_widths": frozen.half_widths},
        },
    )


@dataclass(frozen=True)
class LevelForm:
    """A one-QP-per-level formulation: what the cascade and the least squares differ in.

    ``build(problem, task)`` gives ``(E, bounds, P, q)`` for :func:`level_qp`;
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
    method: str,
) -> Solution:
    """The hierarchy where each level is one QP of ``form``, solved by ``backend``."""
    spec = check_backend(backend)
    check_time_limit(time_limit)
    previous = previous_solution(problem, warm_start)

    def solve_level(k: int, task: Task, frozen: Frozen) -> LevelOutcome:
        with Stopwatch() as sw:
            qp = level_qp(task, frozen, *form.build(problem, task))
            guess = None
            if previous is not None and spec.warm_start:
                guess = form.guess(task, previous.qdd, previous.scales[k])
        result = solve_level_qp(qp, backend, time_limit, guess)
        outcome = LevelOutcome(result.status, solve_time=result.solve_time, build_time=sw.seconds + result.build_time,
                               info=level_info(result, backend))
        if result.status == "optimal":
            outcome.qdd, outcome.target = result.x[: problem.n], form.target(task, result.x)
        return outcome

    extras = {"backend": backend, "warm_start": previous is not None and spec.warm_start}
    return solve_hierarchy(problem, solve_level, freezing, method, extras)
