"""The lexicographic level loop shared by ``qp-cascade`` and ``qp-lexls`` (docs/qp.md).

*Unit size.* The problem is first put in units where its data has size 1
(:class:`UnitProblem`), so that the backends' absolute tolerances and the conditioning of
every level QP are the same whatever the units of the problem: a joint whose box is
narrower than ``QP_FIXED_WIDTH`` times the largest bound is fixed at the middle of its box
and leaves the QP; the other joints are scaled, ``x = qdd / B`` with ``B`` their largest
``|bound|``, so that their box lies in ``[-1, 1]``; and the rows of each level are divided
by their size (largest entries of ``xdd_k`` and of ``g_k = -drift_k - J_k qdd_fixed``, the
part of the task the free joints must make; :class:`Level` for a task asked more than the
box can give).

*Levels.* Level k is one QP (two for the exact cascade) over ``(u, v)``: the command
moves from ``x_{k-1}``, the command after the levels above, only in the null space of their
Jacobians, ``x = x_{k-1} + Z_{k-1} u`` with ``Z_{k-1}`` an orthonormal basis of it; ``v`` are
the level's own variables (the cascade's ``t``, the least-squares slack ``w``)::

    J_k Z u + E_k v = rhs_k - J_k x_{k-1}                   the level's task (eq. 1), unit size
    lower - x_{k-1} <= Z u <= upper - x_{k-1}               the box (eq. 7), unit size
    |u_j| <= sum_i |Z_ij| (upper_i - lower_i)               implied by the box: every variable bounded

(at the first level ``Z = I`` and the box is simple bounds on ``u``; below it, the box
rows are widened by QP_BOX_MARGIN, and a joint the null space does not move, ``|Z_i| <=
RANK_RTOL``, has no row). The levels above are
not constraints of the QP: every value ``J_i qdd`` they reached is kept by construction, to
round-off, and no frozen equality rows make the QP degenerate. The level's own rows are
presolved (:func:`independent_equalities`) to independent ones, or to a proof that they
are inconsistent.

*Freezing.* After level k its Jacobian joins those above, whether it was executed or not:
an executed level keeps the value its command gives it; a level that its backend reports
infeasible, fails or times out keeps ``J_k qdd`` at its value at the command after level
``k - 1`` and gets scale 0, so that no level below changes it (priority holds, as eq. (3)
does for SNS). The command after level k, ``level_qdd[k]``, is the level's solution
projected into the box (a move of the backend's accuracy, at most; its largest size is
``extras["projection"]``).
"""

from __future__ import annotations

import functools
import math
import operator
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ...errors import MethodError
from ...linalg import orthogonal_complement, svd
from ...problem import Problem, Task
from ...solution import NO_COMMAND, Solution, Status, status_from_scales
from ...tolerances import (
    AGREE_TOL,
    CERTIFIED_FEASIBILITY,
    FULL_RANK_MARGIN,
    QP_ACCURACY,
    QP_BOX_MARGIN,
    QP_EPS_ABS,
    QP_FIXED_WIDTH,
    QP_PINNED_MULTIPLIER,
    QP_RANK_RTOL,
    RANK_RTOL,
)
from .backends import BackendResult, LevelQP, check_backend, check_time_limit, identity, solve_level_qp
from .certificates import farkas_margin


class UnitProblem:
    """The problem in unit size (module docstring).

    Attributes
    ----------
    free : (n,) bool, the joints of the QP, the others fixed at ``qdd_fixed``; None when
        every joint is free (``all_free``); ``fixed_joints`` counts the others.
    B : the unit of the free joints' accelerations (their largest ``|bound|``; 1 with none).
    lower, upper : the free joints' box in units of ``B``, within ``[-1, 1]``.
    qdd_fixed : (n,) the fixed joints' command (the middle of their box), 0 elsewhere; None
        when every joint is free.
    width : (n_free,) ``upper - lower``.
    """

    def __init__(self, problem: Problem) -> None:
        lower, upper = problem.lower, problem.upper
        lows, ups = lower.tolist(), upper.tolist()  # Python floats: n is small
        largest = max(-min(lows), max(ups))  # max |bound|, as lower <= upper
        cut = QP_FIXED_WIDTH * largest
        self.problem = problem
        self.all_free = min(map(operator.sub, ups, lows)) > cut
        self.fixed_joints = 0
        if self.all_free:  # the usual case: B is the largest |bound| already
            self.free = None
            self.qdd_fixed = None
            self.B = largest
        else:
            fixed = (upper - lower) <= cut
            self.free = ~fixed
            self.fixed_joints = int(np.count_nonzero(fixed))
            self.qdd_fixed = np.where(fixed, 0.5 * (lower + upper), 0.0)
            lower, upper = lower[self.free], upper[self.free]
            self.B = float(np.maximum(-lower, upper).max()) if len(lower) else 1.0
        self.lower, self.upper = lower / self.B, upper / self.B
        self.width = self.upper - self.lower

    @property
    def size(self) -> int:
        """Number of free joints."""
        return len(self.lower)

    def level(self, task: Task, least_squares: bool) -> Level:
        """Task ``task`` in unit size (module docstring), its rows divided by
        ``c = max(|xdd|, |g|)`` for the least squares, whose slack is the task error, and by
        ``c = max(kappa |xdd|, |g|)`` for the cascade, whose scale is measured in units of
        ``kappa`` (:class:`Level`)."""
        if self.all_free:
            J, g = task.J, -task.drift
        else:
            J, g = task.J[:, self.free], -task.drift - task.J @ self.qdd_fixed
        size = max(map(abs, task.xdd.tolist()), default=0.0)
        rest = max(map(abs, g.tolist()), default=0.0)
        kappa = 1.0
        if not least_squares and size > rest:
            reach = self.B * _largest_row_sum(J)
            kappa = 1.0 if reach + rest >= size else max((reach + rest) / size, QP_ACCURACY)
        c = max(kappa * size, rest)
        c = c if c > 0.0 else 1.0
        return Level(J=J * (self.B / c), xdd=task.xdd / c, g=g / c, kappa=kappa)

    def least_squares_rows(self, task: Task) -> tuple[np.ndarray, np.ndarray]:
        """``(J, b)``: the rows ``J x = b`` of ``task`` in unit size, those of
        :meth:`level` for the least squares (``b = xdd + g``), in fewer steps when every
        joint is free."""
        if not self.all_free:
            level = self.level(task, least_squares=True)
            return level.J, level.xdd + level.g
        c = max(max(map(abs, task.xdd.tolist())), max(map(abs, task.drift.tolist())))
        c = c if c > 0.0 else 1.0
        return task.J * (self.B / c), (task.xdd - task.drift) / c

    def into_box(self, x: np.ndarray) -> tuple[np.ndarray, float]:
        """``x`` projected into the box, and the size of the move (largest entry)."""
        inside = np.minimum(np.maximum(x, self.lower), self.upper)
        return inside, max(map(abs, (x - inside).tolist()), default=0.0)

    def command(self, x: np.ndarray) -> np.ndarray:
        """``qdd`` (n,) of a unit-size command of the free joints."""
        if self.qdd_fixed is None:  # all_free
            return self.B * x
        qdd = self.qdd_fixed.copy()
        qdd[self.free] = self.B * x
        return qdd

    def unit(self, qdd: np.ndarray) -> np.ndarray:
        """The unit-size command of the free joints of ``qdd`` (n,)."""
        return (qdd if self.all_free else qdd[self.free]) / self.B


def _largest_row_sum(J: np.ndarray) -> float:
    """``max_i sum_j |J_ij|`` (0 for no entry), in Python floats for a small ``J``."""
    if J.size <= 64:
        return max((sum(map(abs, row)) for row in J.tolist()), default=0.0)
    return float(np.abs(J).sum(axis=1).max()) if J.size else 0.0


@dataclass(frozen=True)
class Level:
    """One task in unit size: ``J x = s xdd + g`` is ``J_k qdd + drift_k = s xdd_k`` over the
    free joints, ``g = -drift_k - J_k qdd_fixed``, every side divided by the level's row
    scale (module docstring). ``kappa = min(1, max((reach + |g|) / |xdd|, QP_ACCURACY))`` (a
    smaller scale is 0 to the method's accuracy), ``reach`` the largest row sum of ``|J|``
    (how far the box can move the task; ``|s xdd| <= reach + |g|`` row by row, largest
    entries), is the unit of the cascade's scale:
    a task asked far more than the box can give (``|xdd| = 1e6`` on a box of 1) is executed
    at scales of order ``kappa``, and its QP is posed in ``s / kappa`` so that every
    variable and row has size 1."""

    J: np.ndarray
    xdd: np.ndarray
    g: np.ndarray
    kappa: float


class Frozen:
    """The levels done so far: the command after them ``x`` (in the box), ``Z``, an
    orthonormal basis of the null space of their Jacobians (None while it is the identity),
    and ``moves``, the free joints that null space moves (``|Z_i| > RANK_RTOL``; None when
    it moves every one). Rows proved independent (:func:`proved_independent`) leave the
    null space of the QR factorisation, the others that of the SVD at QP_RANK_RTOL."""

    def __init__(self, unit: UnitProblem) -> None:
        self.unit = unit
        self.x = nearest_to_zero(unit)
        self.Z: np.ndarray | None = None
        self.moves: np.ndarray | None = None  # None while every free joint moves
        self.projection = 0.0

    @property
    def dimension(self) -> int:
        """Number of free directions left."""
        return self.unit.size if self.Z is None else self.Z.shape[1]

    def move(self, x: np.ndarray) -> None:
        """The command after a level: ``x`` projected into the box, the move recorded."""
        self.x, move = self.unit.into_box(x)
        self.projection = max(self.projection, move)

    def freeze(self, J: np.ndarray) -> None:
        """Keep ``J x`` at its value: the null space loses the directions ``J`` sees (rank
        with QP_RANK_RTOL, unit size, the presolve's cut: a direction seen below it moves
        ``J x`` by less than the backends' accuracy, and freezing it would make the levels
        below depend on where in it the command after this level happens to lie, which the
        level leaves undetermined: a task whose ``J`` is 1e-9, hard-125)."""
        JZ = J if self.Z is None else J @ self.Z
        if JZ.size == 0:
            return
        if len(JZ) < JZ.shape[1] and proved_independent(JZ @ JZ.T):  # full row rank, the usual case
            null = orthogonal_complement(JZ)
        else:
            _, sigma, Vt = svd(JZ)
            cut = QP_RANK_RTOL * max(1.0, float(sigma[0]))
            rank = sum(1 for value in sigma.tolist() if value > cut)
            null = Vt[rank:].T
        self.Z = null if self.Z is None else self.Z @ null
        moves = np.einsum("ij,ij->i", self.Z, self.Z) > RANK_RTOL**2
        self.moves = None if moves.all() else moves

    def to_u(self, x: np.ndarray) -> np.ndarray:
        """The step ``u`` with ``x_{k-1} + Z u`` nearest to ``x``."""
        step = x - self.x
        return step if self.Z is None else self.Z.T @ step

    def to_x(self, u: np.ndarray) -> np.ndarray:
        return self.x + (u if self.Z is None else self.Z @ u)


@functools.lru_cache(maxsize=64)
def _hessian(d: int, weight: float, nv: int, P_v: bytes) -> np.ndarray:
    """``diag(weight I_d, P_v)``, the Hessian of :func:`level_qp`, ``P_v`` (nv, nv) as its
    bytes (a template, copied at each use)."""
    P = np.zeros((d + nv, d + nv))
    P[:d, :d] = weight * np.eye(d)
    P[d:, d:] = np.frombuffer(P_v).reshape(nv, nv)
    return P


def level_qp(level: Level, frozen: Frozen, rhs: np.ndarray, weight: float, E: np.ndarray, P_v: np.ndarray,
             q_v: np.ndarray, v_lower: np.ndarray, v_upper: np.ndarray) -> LevelQP:
    """The QP of one level over ``(u, v)`` (module docstring): the rows
    ``J x + E v = rhs``, cost ``weight/2 |x_{k-1} + Z u|^2 + 1/2 v^T P_v v + q_v^T v``
    (constant dropped)."""
    unit, Z, d, nv = frozen.unit, frozen.Z, frozen.dimension, len(q_v)
    P = _hessian(d, weight, nv, P_v.tobytes()).copy()
    x = frozen.x
    b = rhs - level.J @ x
    C = c_lower = c_upper = None
    if Z is None:
        q = np.concatenate((weight * x, q_v))
        A = np.concatenate((level.J, E), axis=1)
        lb = np.concatenate((unit.lower - x, v_lower))
        ub = np.concatenate((unit.upper - x, v_upper))
    else:
        q = np.concatenate((weight * (Z.T @ x), q_v))
        A = np.concatenate((level.J @ Z, E), axis=1)
        moves = frozen.moves
        if moves is None:  # every joint moves, the usual case
            C = np.concatenate((Z, np.zeros((len(Z), nv))), axis=1)
            c_lower = unit.lower - x - QP_BOX_MARGIN
            c_upper = unit.upper - x + QP_BOX_MARGIN
        elif moves.any():
            C = np.concatenate((Z[moves], np.zeros((int(np.count_nonzero(moves)), nv))), axis=1)
            x_moves = x[moves]
            c_lower = unit.lower[moves] - x_moves - QP_BOX_MARGIN
            c_upper = unit.upper[moves] - x_moves + QP_BOX_MARGIN
        reach = unit.width @ np.abs(Z)
        lb = np.concatenate((-reach, v_lower))
        ub = np.concatenate((reach, v_upper))
    return independent_equalities(LevelQP(P=P, q=q, A=A, b=b, C=C, c_lower=c_lower, c_upper=c_upper, lb=lb, ub=ub))


def proved_independent(gram: np.ndarray | list) -> bool:
    """FULL_RANK_MARGIN's determinant test on the Gram matrix ``A A^T`` of the rows of
    ``A``: in Python floats for up to three rows (a list or an array), else numpy's
    determinant (:func:`independent_equalities`)."""
    m = len(gram)
    if m > 3:
        trace = float(np.trace(gram))
        return float(np.linalg.det(gram)) > FULL_RANK_MARGIN * max(1.0, trace) * trace ** (m - 1)
    if m == 0:
        return True
    gram = gram.tolist() if isinstance(gram, np.ndarray) else gram
    trace = sum(gram[i][i] for i in range(m))
    if m == 1:
        det = trace
    elif m == 2:
        det = gram[0][0] * gram[1][1] - gram[0][1] * gram[1][0]
    else:
        (a, b, c), (d, e, f), (g, h, i) = gram
        det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    return det > FULL_RANK_MARGIN * max(1.0, trace) * trace ** (m - 1)


def independent_equalities(qp: LevelQP) -> LevelQP:
    """The presolve: ``A x = b`` reduced to independent rows, ``S_r V_r^T x = U_r^T b`` from
    the SVD ``A = U S V^T`` (rank with QP_RANK_RTOL, unit size). Rows proved independent by
    the determinant of ``A A^T`` (FULL_RANK_MARGIN, the usual case; in Python floats for up
    to three rows) are kept without the SVD.

    Dependent rows come from a task whose rows repeat one another, or whose rows the
    levels above already see (a configuration-space level under a task level), and nearly
    dependent ones from an ill-conditioned task: some backends refuse both even when they
    are consistent (DAQP's exit flag -6, an overdetermined working set; proxqp and piqp
    stall). A direction of singular value below the cut moves its row by less than
    ``QP_RANK_RTOL`` times the size of the variables (a few units, every one is bounded),
    within the backends' accuracy. When the dropped part of ``b``,
    ``u = U_0 U_0^T b``, exceeds ``QP_EPS_ABS * max(1, |b|)`` and ``-u`` is a Farkas
    certificate (certificates.farkas_margin), the rows are inconsistent: the QP is
    marked ``infeasible`` and no backend is called.
    """
    assert qp.A is not None and qp.b is not None  # level_qp's rows J x + E v = rhs
    reduced = independent_rows(qp.A, qp.b)
    if reduced is None:
        return qp
    A, b, u = reduced
    inconsistent = np.max(np.abs(u)) > QP_EPS_ABS * max(1.0, np.max(np.abs(qp.b)))
    infeasible = bool(inconsistent and farkas_margin(qp, u, None) > CERTIFIED_FEASIBILITY)
    return LevelQP(P=qp.P, q=qp.q, A=A, b=b, C=qp.C, c_lower=qp.c_lower, c_upper=qp.c_upper, lb=qp.lb, ub=qp.ub,
                   infeasible=infeasible)


def independent_rows(A: np.ndarray, b: np.ndarray, gram=None) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """None when the rows of ``A`` are independent (:func:`proved_independent` on
    ``gram = A A^T``, computed when not given; else the SVD's rank at QP_RANK_RTOL);
    otherwise ``(S_r V_r^T, U_r^T b, U_0 U_0^T b)`` from the SVD ``A = U S V^T``: the
    independent rows, with ``|A x - b|^2 = |S_r V_r^T x - U_r^T b|^2 + |U_0^T b|^2``, and the
    part of ``b`` no ``x`` reaches (:func:`independent_equalities`)."""
    if A.shape[1] == 0:  # no variable: no row is reached
        return A[:0], b[:0], b
    # more rows than variables are dependent: no determinant to compute
    if len(A) <= A.shape[1] and proved_independent(A @ A.T if gram is None else gram):
        return None
    U, sigma, Vt = svd(A)
    rank = int(np.count_nonzero(sigma > QP_RANK_RTOL * max(1.0, sigma[0] if len(sigma) else 0.0)))
    if rank == len(A):
        return None
    return sigma[:rank, None] * Vt[:rank], U[:, :rank].T @ b, U[:, rank:] @ (U[:, rank:].T @ b)


@dataclass
class LevelOutcome:
    """One level's result: ``x``, the unit-size command of the level's solution, is
    meaningful when ``status == "optimal"``, and ``pinned`` (free joints, or None) marks the
    joints it holds at a bound (:func:`pinned_joints`; None at the last level of
    :func:`solve_one_qp_per_level`, which freezes nothing); ``info`` goes to
    ``Solution.extras["levels"][k]``."""

    status: str
    x: np.ndarray | None = None
    pinned: np.ndarray | None = None
    solve_time: float = 0.0
    build_time: float = 0.0
    info: dict = field(default_factory=dict)


def proved_infeasible(qp: LevelQP, result: BackendResult) -> bool:
    """Whether a level QP that ``result`` did not solve is infeasible: marked so by the
    presolve, or the backend's multipliers are a Farkas certificate with the relative margin
    CERTIFIED_FEASIBILITY (certificates.farkas_margin). The multipliers of a backend that
    stopped early (iteration limit, time limit) often diverge along such a certificate: the
    level is then ``infeasible`` whatever status the backend gave."""
    return qp.infeasible or farkas_margin(qp, result.y, result.z) > CERTIFIED_FEASIBILITY


def pinned_joints(result: BackendResult, frozen: Frozen) -> np.ndarray | None:
    """The free joints a level's solution pins at a bound: those whose bound has a
    multiplier above QP_PINNED_MULTIPLIER (unit size). By complementary slackness such a
    joint is at that bound in every optimal command of the level, so freezing it changes
    no level below; it takes from them the box rows that meet at the command with no room
    between them, on which backends decide feasibility by round-off. None when the backend
    gave no multipliers."""
    if frozen.Z is None:
        return None if result.z_box is None else np.abs(result.z_box[: frozen.unit.size]) > QP_PINNED_MULTIPLIER
    if result.z is None or result.z.size == 0:
        return None
    if frozen.moves is None:
        return np.abs(result.z) > QP_PINNED_MULTIPLIER
    pinned = np.zeros(frozen.unit.size, dtype=bool)
    pinned[frozen.moves] = np.abs(result.z) > QP_PINNED_MULTIPLIER
    return pinned


def fitted_scale(task: Task, qdd: np.ndarray, achieved: np.ndarray | None = None) -> float:
    """The scale the command executes: ``s = <J qdd + drift, xdd> / |xdd|^2`` clipped to
    [0, 1], the component of the achieved task acceleration along the desired one (eq. 1);
    1 when ``xdd = 0``. Exact for the cascade, whose command keeps the direction.
    ``achieved``, ``J qdd + drift``, is computed when not given."""
    achieved = task.J @ qdd + task.drift if achieved is None else achieved
    return _fitted(achieved.tolist(), task.xdd.tolist())


def _fitted(achieved: list, xdd: list) -> float:
    """:func:`fitted_scale` of Python floats (a task has a few rows)."""
    norm2 = sum(map(operator.mul, xdd, xdd))
    if norm2 == 0.0:
        return 1.0
    return min(max(sum(map(operator.mul, achieved, xdd)) / norm2, 0.0), 1.0)


def least_squares_answer(problem: Problem, qdd: np.ndarray, solved: list[bool],
                         level_statuses: list[str]) -> tuple[np.ndarray, Status]:
    """The scales (:func:`fitted_scale`, 0 for a level not ``solved``) and the status of a
    least-squares answer: ``timeout`` or ``failed`` when a level was; ``optimal`` only when
    every task error is within ``QP_ACCURACY (1 + |xdd_k|)`` (every task met, to the
    methods' accuracy); else ``infeasible`` when no scale is positive, ``scaled`` otherwise."""
    fitted, met = [], True
    for task, ok in zip(problem.tasks, solved):  # in Python floats: a task has a few rows
        achieved, xdd = (task.J @ qdd + task.drift).tolist(), task.xdd.tolist()
        fitted.append(_fitted(achieved, xdd) if ok else 0.0)
        if met:
            met = math.dist(achieved, xdd) <= QP_ACCURACY * (1.0 + math.hypot(*xdd))
    scales = np.array(fitted)
    for status in NO_COMMAND:
        if status in level_statuses:
            return scales, status
    if met:
        return scales, Status.OPTIMAL
    return scales, Status.INFEASIBLE if not any(s > 0.0 for s in fitted) else Status.SCALED


def nearest_to_zero(problem: Problem | UnitProblem) -> np.ndarray:
    """The point of the box nearest to 0 (of a problem, or in unit size), the command when no level is solved."""
    return np.minimum(np.maximum(problem.lower, 0.0), problem.upper)


def snapped_status(scales: np.ndarray, level_statuses: list[str]) -> Status:
    """``timeout`` or ``failed`` when a level was, else the status of the scales, a scale
    within ``AGREE_TOL`` of 1 counting as 1 (a QP answers to its accuracy; the scales
    themselves are reported as solved)."""
    for status in NO_COMMAND:
        if status in level_statuses:
            return status
    return status_from_scales([1.0 if s >= 1.0 - AGREE_TOL else s for s in np.asarray(scales).tolist()])


def solve_hierarchy(
    unit: UnitProblem,
    solve_level: Callable[[int, Level, Frozen], LevelOutcome],
    method: str,
    extras: dict,
    least_squares: bool = False,
) -> Solution:
    """Run ``solve_level(k, level, frozen)`` level by level, freezing each level (module docstring).

    A level is executed when its backend solved it and, for the cascade (not
    ``least_squares``), its command executes it at a scale above ``QP_ACCURACY``: a
    smaller scale is 0 to the method's accuracy (``|s xdd_k|`` within the tolerance of the
    direction, ``QP_ACCURACY (1 + |xdd_k|)``), and moving the command for it would take
    freedom from the levels below for nothing. The scale of a level executed is read from
    the final command by :func:`fitted_scale` (what is executed, the levels below
    included); a level not executed has scale 0.
    ``Solution.solve_time`` is the sum of the backends' own times, ``extras["build_time"]``
    the sum of the time spent building their matrices and the null spaces; the status is
    :func:`snapped_status` (:func:`least_squares_answer` when ``least_squares``).
    ``level_qdd[k]`` is the command after level k, the answer to the stack cut after k.
    """
    problem = unit.problem
    frozen = Frozen(unit)
    solved, levels, solve_time, build_time = [], [], 0.0, 0.0
    level_qdd = np.empty((problem.levels, problem.n))
    for k, task in enumerate(problem.tasks):
        start = time.perf_counter()
        level = unit.level(task, least_squares)
        build_time += time.perf_counter() - start
        outcome = solve_level(k, level, frozen)
        executed = outcome.status == "optimal"
        if executed and not least_squares:  # the scale in unit size: every row of the level divided alike
            executed = _fitted((level.J @ outcome.x - level.g).tolist(), level.xdd.tolist()) > QP_ACCURACY
        solved.append(executed)
        start = time.perf_counter()
        if executed:
            assert outcome.x is not None  # an optimal level has its command (LevelOutcome)
            frozen.move(outcome.x)
        if k + 1 < problem.levels:
            rows = level.J
            if executed and outcome.pinned is not None and outcome.pinned.any():
                rows = np.concatenate((rows, identity(unit.size)[outcome.pinned]))
            frozen.freeze(rows)
        level_qdd[k] = unit.command(frozen.x)
        solve_time += outcome.solve_time
        build_time += outcome.build_time + time.perf_counter() - start
        levels.append({"status": outcome.status, **outcome.info})
    qdd = level_qdd[-1]
    statuses = [level["status"] for level in levels]
    if least_squares:
        scales, status = least_squares_answer(problem, qdd, solved, statuses)
    else:
        scales = np.array([fitted_scale(task, qdd) if ok else 0.0 for task, ok in zip(problem.tasks, solved)])
        status = snapped_status(scales, statuses)
    return Solution(
        qdd=qdd,
        scales=scales,
        status=status,
        method=method,
        solve_time=solve_time,
        level_qdd=level_qdd,
        extras={
            **extras,
            "build_time": build_time,
            "levels": levels,
            "projection": unit.B * frozen.projection,
            "fixed_joints": unit.fixed_joints,
        },
    )


@dataclass(frozen=True)
class LevelForm:
    """A one-QP-per-level formulation: what the cascade and the least squares differ in.

    ``build(level) -> (rhs, weight, E, P_v, q_v, v_lower, v_upper)`` for :func:`level_qp`;
    ``guess(level, x, scale) -> v`` the warm start of the level's own variables from a
    previous unit-size command ``x`` and scale.
    """

    build: Callable[[Level], tuple]
    guess: Callable[[Level, np.ndarray, float], np.ndarray]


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
    return {"backend": backend, "raw_status": result.raw_status, "solve_time": result.solve_time,
            "polished": result.polished}


def warm_guess(frozen: Frozen, x: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The warm start ``(u, v)`` of a level from a previous unit-size command ``x``."""
    return np.concatenate([frozen.to_u(x), v])


def solve_one_qp_per_level(
    problem: Problem,
    form: LevelForm,
    backend: str,
    time_limit: float,
    warm_start: Solution | None,
    method: str,
    least_squares: bool = False,
) -> Solution:
    """The hierarchy where each level is one QP of ``form``, solved by ``backend``."""
    spec = check_backend(backend)
    check_time_limit(time_limit)
    previous = previous_solution(problem, warm_start)
    unit = UnitProblem(problem)
    x_previous = None if previous is None or not spec.warm_start else unit.unit(previous.qdd)

    def solve_level(k: int, level: Level, frozen: Frozen) -> LevelOutcome:
        start = time.perf_counter()
        qp = level_qp(level, frozen, *form.build(level))
        guess = None
        if x_previous is not None:
            assert previous is not None  # x_previous is its command
            guess = warm_guess(frozen, x_previous, form.guess(level, x_previous, previous.scales[k]))
        built = time.perf_counter() - start
        result = solve_level_qp(qp, backend, time_limit, guess)
        if result.status in NO_COMMAND and proved_infeasible(qp, result):
            result.status = "infeasible"
        outcome = LevelOutcome(result.status, solve_time=result.solve_time, build_time=built + result.build_time,
                               info=level_info(result, backend))
        if result.status == "optimal":
            assert result.x is not None  # an optimal result has its x (BackendResult)
            outcome.x = frozen.to_x(result.x[: frozen.dimension])
            if k + 1 < problem.levels:  # the last level freezes nothing
                outcome.pinned = pinned_joints(result, frozen)
        return outcome

    extras = {"backend": backend, "warm_start": x_previous is not None}
    return solve_hierarchy(unit, solve_level, method, extras, least_squares)
