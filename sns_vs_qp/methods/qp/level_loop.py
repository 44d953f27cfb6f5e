"""The level loop of ``qp-cascade`` and ``qp-lexls``: each level solved, then frozen (docs/qp.md).

Level by level, in unit size (unit_size.py): a level executed moves the command to its
solution projected into the box (a move of the backend's accuracy, at most; its largest
size is ``extras["projection"]``), and its Jacobian joins those of the levels above
(frozen.py), whether it was executed or not. A level that its backend reports
infeasible, fails or times out keeps ``J_k qdd`` at its value at the command after level
``k - 1`` and gets scale 0, so that no level below changes it (priority holds, as eq. (3)
does for SNS). ``level_qdd[k]`` is the command after level k.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ...errors import MethodError
from ...problem import Problem
from ...solution import Solution
from ...tolerances import QP_ACCURACY
from .answer import _fitted, fitted_scale, least_squares_answer, snapped_status
from .backends import BackendResult, Kept
from .frozen import Frozen
from .unit_size import Level, UnitProblem


# made once per size, not at each use
@functools.lru_cache(maxsize=32)
def identity(n: int) -> np.ndarray:
    """``I_n``, read only (cached per size: rows and copies are taken from it, it is never written)."""
    eye = np.eye(n)
    eye.flags.writeable = False
    return eye


@dataclass
class LevelOutcome:
    """One level's result: ``x``, the unit-size command of the level's solution, is
    meaningful when ``status == "optimal"``, and ``pinned`` (free joints, or None) marks the
    joints it holds at a bound (:func:`~sns_vs_qp.methods.qp.frozen.pinned_joints`; None at
    the last level of :func:`~sns_vs_qp.methods.qp.one_qp_per_level.solve_one_qp_per_level`,
    which freezes nothing); ``info`` goes to ``Solution.extras["levels"][k]``."""

    status: str
    x: np.ndarray | None = None
    pinned: np.ndarray | None = None
    solve_time: float = 0.0
    build_time: float = 0.0
    info: dict = field(default_factory=dict)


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
    the final command by :func:`~sns_vs_qp.methods.qp.answer.fitted_scale` (what is executed, the levels below
    included); a level not executed has scale 0.
    ``Solution.solve_time`` is the sum of the backends' own times, ``extras["build_time"]``
    the sum of the time spent building their matrices and the null spaces; the status is
    :func:`~sns_vs_qp.methods.qp.answer.snapped_status`
    (:func:`~sns_vs_qp.methods.qp.answer.least_squares_answer` when ``least_squares``).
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
        if executed:
            assert outcome.x is not None  # an optimal level has its command (LevelOutcome)
            x = outcome.x
            if not least_squares:  # the scale in unit size: every row of the level divided alike
                executed = _fitted((level.J.dot(x) - level.g).tolist(), level.xdd.tolist()) > QP_ACCURACY
        solved.append(executed)
        start = time.perf_counter()
        if executed:
            frozen.move(x)
        if k + 1 < problem.levels:
            rows = level.J
            if executed and outcome.pinned is not None and any(outcome.pinned.tolist()):
                rows = np.concatenate((rows, identity(unit.size)[outcome.pinned]))
            frozen.freeze(rows)
        unit.command(frozen.x, out=level_qdd[k])
        solve_time += outcome.solve_time
        build_time += outcome.build_time + time.perf_counter() - start
        levels.append({"status": outcome.status, **outcome.info})
    qdd = level_qdd[-1]
    statuses = [level["status"] for level in levels]
    if least_squares:
        scales, status = least_squares_answer(problem, qdd, solved, statuses)
    else:
        fitted = [fitted_scale(task, qdd) if ok else 0.0 for task, ok in zip(problem.tasks, solved)]
        scales, status = np.array(fitted), snapped_status(fitted, statuses)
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


def solved_before(previous: Solution | None, k: int) -> bool:
    """Whether the answer ``previous`` solved level ``k`` (its ``extras["levels"][k]`` is
    ``optimal``, or it has no such record: another method's answer), so that its command
    starts the level. A level it found infeasible or could not solve gave no solution to
    start from: the backend starts cold."""
    levels = None if previous is None else previous.extras.get("levels")
    if not isinstance(levels, list) or k >= len(levels) or not isinstance(levels[k], dict):
        return previous is not None
    return levels[k].get("status") == "optimal"


def kept_object(previous: Solution | None, k: int, warm: bool) -> Kept | None:
    """For a call warm-started from ``previous``: the backend object that answer kept for
    level ``k`` (its ``extras["levels"][k]["kept"]``, taken from it: one answer holds it at a
    time) when the level is ``warm``-started, else a new empty
    :class:`~sns_vs_qp.methods.qp.backends.types.Kept` for the backend to fill (a kept object
    starts from its last iterate, which a level started cold must not); None for a cold
    call, whose backend keeps nothing."""
    if previous is None:
        return None
    levels = previous.extras.get("levels")
    record = levels[k] if isinstance(levels, list) and k < len(levels) else None
    kept = record.pop("kept", None) if isinstance(record, dict) else None
    return kept if warm and isinstance(kept, Kept) else Kept()


def level_info(result: BackendResult, backend: str) -> dict:
    """The per-level extras of one backend solve."""
    return {"backend": backend, "raw_status": result.raw_status, "solve_time": result.solve_time,
            "polished": result.polished}


def warm_guess(frozen: Frozen, x: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The warm start ``(u, v)`` of a level from a previous unit-size command ``x``."""
    return np.concatenate([frozen.to_u(x), v])

